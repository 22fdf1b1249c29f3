//! PLY point clouds (Greg Turk's format, as written by Open3D, MeshLab, COLMAP, pi3/VGGT demos).
//!
//! Reads `ascii` and `binary_little_endian` files: the `vertex` element's `x`, `y`, `z`
//! (any scalar type) and optional `confidence` (any scalar type); every other property and
//! element is skipped, `list` properties (faces) included. Big-endian files are refused with
//! a clear error. Writes binary little-endian clouds (x y z as float or double, optional
//! float confidence) for tests and tools. Every error names the file.
//!
//! The header's element counts are untrusted: before any of them sizes an allocation or a
//! loop, the elements that are read (those up to `vertex`) are checked against the data
//! bytes, each record at its smallest encoding ([`PlyError::CountExceedsData`]).
//! Format reference: <http://paulbourke.net/dataformats/ply/>.

use fpl_core::cloud::PointCloud;
use nalgebra::Point3;
use std::path::Path;
use thiserror::Error;

/// Why a PLY file could not be read or written.
#[derive(Debug, Error)]
pub enum PlyError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The file does not start with the `ply` magic line.
    #[error("{path}: not a PLY file (no 'ply' magic line)")]
    NotPly {
        /// The file.
        path: String,
    },
    /// A header line could not be understood.
    #[error("{path}: bad PLY header line {line}: {reason}")]
    BadHeader {
        /// The file.
        path: String,
        /// 1-based header line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The data are big endian, which this reader does not support.
    #[error("{path}: binary_big_endian PLY is not supported (convert to binary_little_endian)")]
    BigEndian {
        /// The file.
        path: String,
    },
    /// There is no `vertex` element.
    #[error("{path}: PLY has no 'vertex' element")]
    NoVertexElement {
        /// The file.
        path: String,
    },
    /// The `vertex` element has zero vertices.
    #[error("{path}: PLY has zero vertices")]
    NoVertices {
        /// The file.
        path: String,
    },
    /// A coordinate property is missing or is a list.
    #[error("{path}: vertex element has no scalar property '{name}'")]
    MissingCoordinate {
        /// The file.
        path: String,
        /// `x`, `y` or `z`.
        name: &'static str,
    },
    /// The data end before the header's counts are reached.
    #[error("{path}: data truncated in element '{element}' record {record} of {count}")]
    Truncated {
        /// The file.
        path: String,
        /// Element being read.
        element: String,
        /// 0-based record where the data ran out.
        record: usize,
        /// Records announced by the header.
        count: usize,
    },
    /// The header announces more records than the data after it could hold, even with every
    /// record at its smallest (checked before anything is allocated for them).
    #[error(
        "{path}: element '{element}' claims {count} records of at least {min_record_bytes} \
         bytes each, but only {available_bytes} bytes of data follow the header"
    )]
    CountExceedsData {
        /// The file.
        path: String,
        /// Element whose count is impossible.
        element: String,
        /// Records announced by the header.
        count: usize,
        /// Smallest encoding of one record in the file's format.
        min_record_bytes: usize,
        /// Data bytes left for this element once the earlier elements take their minimum.
        available_bytes: usize,
    },
    /// An ASCII value does not parse as its declared type.
    #[error("{path}: bad value '{token}' for property '{property}' of {element} record {record}")]
    BadValue {
        /// The file.
        path: String,
        /// Element being read.
        element: String,
        /// 0-based record.
        record: usize,
        /// Property name.
        property: String,
        /// The text found.
        token: String,
    },
}

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    /// Reads a little-endian value at the start of `b` (which holds at least `size()` bytes).
    #[inline]
    fn read_le(self, b: &[u8]) -> Option<f64> {
        fn arr<const N: usize>(b: &[u8]) -> Option<[u8; N]> {
            b.get(..N)?.try_into().ok()
        }
        Some(match self {
            Self::I8 => f64::from(i8::from_le_bytes(arr(b)?)),
            Self::U8 => f64::from(u8::from_le_bytes(arr(b)?)),
            Self::I16 => f64::from(i16::from_le_bytes(arr(b)?)),
            Self::U16 => f64::from(u16::from_le_bytes(arr(b)?)),
            Self::I32 => f64::from(i32::from_le_bytes(arr(b)?)),
            Self::U32 => f64::from(u32::from_le_bytes(arr(b)?)),
            Self::F32 => f64::from(f32::from_le_bytes(arr(b)?)),
            Self::F64 => f64::from_le_bytes(arr(b)?),
        })
    }

    /// Parses an ASCII value; f32 properties parse directly as f32 (no double rounding).
    fn parse_text(self, token: &str) -> Option<f64> {
        match self {
            Self::F32 => token.parse::<f32>().ok().map(f64::from),
            Self::F64 => token.parse::<f64>().ok(),
            _ => {
                let v = token.parse::<i64>().ok()?;
                let (lo, hi) = match self {
                    Self::I8 => (i64::from(i8::MIN), i64::from(i8::MAX)),
                    Self::U8 => (0, i64::from(u8::MAX)),
                    Self::I16 => (i64::from(i16::MIN), i64::from(i16::MAX)),
                    Self::U16 => (0, i64::from(u16::MAX)),
                    Self::I32 => (i64::from(i32::MIN), i64::from(i32::MAX)),
                    _ => (0, i64::from(u32::MAX)),
                };
                (lo..=hi).contains(&v).then_some(v as f64)
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

impl Element {
    /// Smallest number of bytes one record can take: binary, every list empty (its count
    /// alone); ASCII, one character and one separator per value (lists: their count).
    fn min_record_bytes(&self, format: Format) -> usize {
        self.properties
            .iter()
            .map(|p| match (format, &p.kind) {
                (Format::Ascii, _) => 2,
                (Format::BinaryLe, Kind::Scalar(s)) => s.size(),
                (Format::BinaryLe, Kind::List { count, .. }) => count.size(),
            })
            .sum()
    }

    /// Record size in bytes when no property is a list.
    fn fixed_stride(&self) -> Option<usize> {
        self.properties.iter().try_fold(0, |acc, p| match p.kind {
            Kind::Scalar(s) => Some(acc + s.size()),
            Kind::List { .. } => None,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    BinaryLe,
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the data after `end_header`.
    data_start: usize,
}

fn bad_header(path: &str, line: usize, reason: impl Into<String>) -> PlyError {
    PlyError::BadHeader {
        path: path.to_owned(),
        line,
        reason: reason.into(),
    }
}

fn parse_header(bytes: &[u8], path: &str) -> Result<Header, PlyError> {
    if !(bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n")) {
        return Err(PlyError::NotPly {
            path: path.to_owned(),
        });
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut pos = 0usize;
    let mut line_no = 0usize;
    loop {
        let rest = bytes.get(pos..).unwrap_or_default();
        let Some(nl) = rest.iter().position(|&b| b == b'\n') else {
            return Err(bad_header(
                path,
                line_no + 1,
                "header ends without 'end_header'",
            ));
        };
        line_no += 1;
        let raw = rest.get(..nl).unwrap_or_default();
        pos += nl + 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| bad_header(path, line_no, "not UTF-8 text"))?
            .trim();
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ply"] | [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", "ascii", _] => format = Some(Format::Ascii),
            ["format", "binary_little_endian", _] => format = Some(Format::BinaryLe),
            ["format", "binary_big_endian", _] => {
                return Err(PlyError::BigEndian {
                    path: path.to_owned(),
                });
            }
            ["element", name, count] => {
                let count = count.parse().map_err(|_| {
                    bad_header(path, line_no, format!("bad element count '{count}'"))
                })?;
                elements.push(Element {
                    name: (*name).to_owned(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", count, item, name] => {
                let kind = match (Scalar::parse(count), Scalar::parse(item)) {
                    (Some(count), Some(item)) => Kind::List { count, item },
                    _ => {
                        return Err(bad_header(
                            path,
                            line_no,
                            format!("unknown type in '{line}'"),
                        ));
                    }
                };
                push_property(&mut elements, path, line_no, name, kind)?;
            }
            ["property", ty, name] => {
                let kind = Scalar::parse(ty)
                    .map(Kind::Scalar)
                    .ok_or_else(|| bad_header(path, line_no, format!("unknown type '{ty}'")))?;
                push_property(&mut elements, path, line_no, name, kind)?;
            }
            ["end_header"] => break,
            _ => return Err(bad_header(path, line_no, format!("cannot parse '{line}'"))),
        }
    }
    let format = format.ok_or_else(|| bad_header(path, line_no, "no 'format' line"))?;
    Ok(Header {
        format,
        elements,
        data_start: pos,
    })
}

/// Checks the counts of the elements that are read (those up to the vertex element) against
/// the data bytes: those elements, each record at its smallest, must fit. Counts from the
/// header size allocations and loops only after this check.
fn check_counts(
    elements: &[Element],
    format: Format,
    data_len: usize,
    path: &str,
) -> Result<(), PlyError> {
    // ASCII: the last value of the file needs no separator after it.
    let slack = usize::from(format == Format::Ascii);
    let mut available = data_len.saturating_add(slack);
    for element in elements {
        let min_record_bytes = element.min_record_bytes(format);
        let needed = element.count.checked_mul(min_record_bytes);
        match needed {
            Some(needed) if needed <= available => available -= needed,
            _ => {
                return Err(PlyError::CountExceedsData {
                    path: path.to_owned(),
                    element: element.name.clone(),
                    count: element.count,
                    min_record_bytes,
                    available_bytes: available.saturating_sub(slack),
                });
            }
        }
    }
    Ok(())
}

fn push_property(
    elements: &mut [Element],
    path: &str,
    line: usize,
    name: &str,
    kind: Kind,
) -> Result<(), PlyError> {
    let element = elements
        .last_mut()
        .ok_or_else(|| bad_header(path, line, "property before any element"))?;
    element.properties.push(Property {
        name: name.to_owned(),
        kind,
    });
    Ok(())
}

/// Where the wanted vertex properties are: property indices.
struct VertexLayout {
    xyz: [usize; 3],
    confidence: Option<usize>,
}

fn vertex_layout(vertex: &Element, path: &str) -> Result<VertexLayout, PlyError> {
    let find = |name: &str| {
        vertex
            .properties
            .iter()
            .position(|p| p.name == name && matches!(p.kind, Kind::Scalar(_)))
    };
    let mut xyz = [0usize; 3];
    for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = find(name).ok_or(PlyError::MissingCoordinate {
            path: path.to_owned(),
            name,
        })?;
    }
    Ok(VertexLayout {
        xyz,
        confidence: find("confidence"),
    })
}

/// Reads a PLY file into a point cloud.
pub fn read_ply(path: &Path) -> Result<PointCloud, PlyError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| PlyError::Io {
        path: name.clone(),
        source,
    })?;
    parse_ply(&bytes, &name)
}

/// Parses the bytes of a PLY file; `path` is only used in error messages.
pub fn parse_ply(bytes: &[u8], path: &str) -> Result<PointCloud, PlyError> {
    let header = parse_header(bytes, path)?;
    let vertex_index = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or(PlyError::NoVertexElement {
            path: path.to_owned(),
        })?;
    let vertex = header
        .elements
        .get(vertex_index)
        .ok_or(PlyError::NoVertexElement {
            path: path.to_owned(),
        })?;
    let layout = vertex_layout(vertex, path)?;
    if vertex.count == 0 {
        return Err(PlyError::NoVertices {
            path: path.to_owned(),
        });
    }
    let data = bytes.get(header.data_start..).unwrap_or_default();
    let read = header.elements.get(..=vertex_index).unwrap_or_default();
    check_counts(read, header.format, data.len(), path)?;
    let before = header.elements.get(..vertex_index).unwrap_or_default();
    match header.format {
        Format::BinaryLe => {
            let mut reader = BinaryReader { data, pos: 0, path };
            for element in before {
                reader.skip_element(element)?;
            }
            reader.read_vertices(vertex, &layout)
        }
        Format::Ascii => {
            let text = String::from_utf8_lossy(data);
            let mut reader = AsciiReader {
                tokens: text.split_ascii_whitespace(),
                path,
            };
            for element in before {
                reader.read_element(element, None)?;
            }
            let mut sink = VertexSink::new(vertex.count, layout);
            reader.read_element(vertex, Some(&mut sink))?;
            Ok(sink.finish())
        }
    }
}

/// Collects vertices as records are decoded.
struct VertexSink {
    layout: VertexLayout,
    points: Vec<Point3<f64>>,
    confidence: Option<Vec<f32>>,
}

impl VertexSink {
    fn new(count: usize, layout: VertexLayout) -> Self {
        let confidence = layout.confidence.map(|_| Vec::with_capacity(count));
        Self {
            layout,
            points: Vec::with_capacity(count),
            confidence,
        }
    }

    /// Takes one record given as a function from property index to value.
    #[inline]
    fn push(&mut self, value: impl Fn(usize) -> f64) {
        let [ix, iy, iz] = self.layout.xyz;
        self.points
            .push(Point3::new(value(ix), value(iy), value(iz)));
        if let (Some(ic), Some(c)) = (self.layout.confidence, self.confidence.as_mut()) {
            c.push(value(ic) as f32);
        }
    }

    fn finish(self) -> PointCloud {
        PointCloud {
            points: self.points,
            confidence: self.confidence,
        }
    }
}

struct BinaryReader<'a> {
    data: &'a [u8],
    pos: usize,
    path: &'a str,
}

impl BinaryReader<'_> {
    fn truncated(&self, element: &Element, record: usize) -> PlyError {
        PlyError::Truncated {
            path: self.path.to_owned(),
            element: element.name.clone(),
            record,
            count: element.count,
        }
    }

    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.pos.checked_add(n)?;
        let out = self.data.get(self.pos..end)?;
        self.pos = end;
        Some(out)
    }

    /// Reads one record of an element with lists, calling `f(property index, value)` for scalars.
    fn read_record(&mut self, element: &Element, mut f: impl FnMut(usize, f64)) -> Option<()> {
        for (i, p) in element.properties.iter().enumerate() {
            match p.kind {
                Kind::Scalar(s) => {
                    let v = s.read_le(self.take(s.size())?)?;
                    f(i, v);
                }
                Kind::List { count, item } => {
                    let n = count.read_le(self.take(count.size())?)?;
                    let n = if n >= 0.0 { n as usize } else { return None };
                    self.take(n.checked_mul(item.size())?)?;
                }
            }
        }
        Some(())
    }

    fn skip_element(&mut self, element: &Element) -> Result<(), PlyError> {
        if let Some(stride) = element.fixed_stride() {
            let total = stride.checked_mul(element.count);
            return match total.and_then(|t| self.take(t)) {
                Some(_) => Ok(()),
                None => Err(self.truncated(element, (self.data.len() - self.pos) / stride.max(1))),
            };
        }
        for record in 0..element.count {
            self.read_record(element, |_, _| {})
                .ok_or_else(|| self.truncated(element, record))?;
        }
        Ok(())
    }

    fn read_vertices(
        &mut self,
        vertex: &Element,
        layout: &VertexLayout,
    ) -> Result<PointCloud, PlyError> {
        let mut sink = VertexSink::new(
            vertex.count,
            VertexLayout {
                xyz: layout.xyz,
                confidence: layout.confidence,
            },
        );
        match vertex.fixed_stride() {
            Some(stride) => {
                let available = self.data.len().saturating_sub(self.pos) / stride.max(1);
                if available < vertex.count {
                    return Err(self.truncated(vertex, available));
                }
                let offsets: Vec<(usize, Scalar)> = vertex
                    .properties
                    .iter()
                    .scan(0usize, |off, p| {
                        let s = match p.kind {
                            Kind::Scalar(s) => s,
                            Kind::List { .. } => Scalar::U8,
                        };
                        let at = *off;
                        *off += s.size();
                        Some((at, s))
                    })
                    .collect();
                let records = self.take(stride * vertex.count).unwrap_or_default();
                for record in records.chunks_exact(stride) {
                    sink.push(|i| {
                        offsets
                            .get(i)
                            .and_then(|&(at, s)| s.read_le(record.get(at..)?))
                            .unwrap_or(f64::NAN)
                    });
                }
            }
            None => {
                let mut values = vec![0.0; vertex.properties.len()];
                for record in 0..vertex.count {
                    self.read_record(vertex, |i, v| {
                        if let Some(slot) = values.get_mut(i) {
                            *slot = v;
                        }
                    })
                    .ok_or_else(|| self.truncated(vertex, record))?;
                    sink.push(|i| values.get(i).copied().unwrap_or(f64::NAN));
                }
            }
        }
        Ok(sink.finish())
    }
}

struct AsciiReader<'a, I> {
    tokens: I,
    path: &'a str,
}

impl<'a, I: Iterator<Item = &'a str>> AsciiReader<'a, I> {
    fn next_value(
        &mut self,
        element: &Element,
        record: usize,
        p: &Property,
        ty: Scalar,
    ) -> Result<f64, PlyError> {
        let Some(token) = self.tokens.next() else {
            return Err(PlyError::Truncated {
                path: self.path.to_owned(),
                element: element.name.clone(),
                record,
                count: element.count,
            });
        };
        ty.parse_text(token).ok_or_else(|| PlyError::BadValue {
            path: self.path.to_owned(),
            element: element.name.clone(),
            record,
            property: p.name.clone(),
            token: token.to_owned(),
        })
    }

    fn read_element(
        &mut self,
        element: &Element,
        mut sink: Option<&mut VertexSink>,
    ) -> Result<(), PlyError> {
        if element.properties.is_empty() {
            // Records without properties take no text, however many the header announces.
            return Ok(());
        }
        let mut values = vec![0.0; element.properties.len()];
        for record in 0..element.count {
            for (i, p) in element.properties.iter().enumerate() {
                match p.kind {
                    Kind::Scalar(s) => {
                        let v = self.next_value(element, record, p, s)?;
                        if let Some(slot) = values.get_mut(i) {
                            *slot = v;
                        }
                    }
                    Kind::List { count, item } => {
                        let n = self.next_value(element, record, p, count)?;
                        for _ in 0..(n.max(0.0) as usize) {
                            self.next_value(element, record, p, item)?;
                        }
                    }
                }
            }
            if let Some(sink) = sink.as_deref_mut() {
                sink.push(|i| values.get(i).copied().unwrap_or(f64::NAN));
            }
        }
        Ok(())
    }
}

/// Storage type of the coordinates written by [`encode_ply`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordinateType {
    /// 32-bit `float` (the usual choice; rounds the coordinates).
    Float32,
    /// 64-bit `double` (exact).
    Float64,
}

/// Encodes a cloud as binary little-endian PLY: `x y z` and, if present, `float confidence`.
pub fn encode_ply(cloud: &PointCloud, coordinates: CoordinateType) -> Vec<u8> {
    let ty = match coordinates {
        CoordinateType::Float32 => "float",
        CoordinateType::Float64 => "double",
    };
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment floorplan_localizer\nelement vertex {}\n",
        cloud.len()
    );
    for axis in ["x", "y", "z"] {
        header.push_str(&format!("property {ty} {axis}\n"));
    }
    let conf = cloud.confidence.as_ref().filter(|c| c.len() == cloud.len());
    if conf.is_some() {
        header.push_str("property float confidence\n");
    }
    header.push_str("end_header\n");
    let mut out = header.into_bytes();
    for (i, p) in cloud.points.iter().enumerate() {
        for c in [p.x, p.y, p.z] {
            match coordinates {
                CoordinateType::Float32 => out.extend_from_slice(&(c as f32).to_le_bytes()),
                CoordinateType::Float64 => out.extend_from_slice(&c.to_le_bytes()),
            }
        }
        if let Some(v) = conf.and_then(|c| c.get(i)) {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Writes [`encode_ply`] to a file.
pub fn write_ply(
    path: &Path,
    cloud: &PointCloud,
    coordinates: CoordinateType,
) -> Result<(), PlyError> {
    std::fs::write(path, encode_ply(cloud, coordinates)).map_err(|source| PlyError::Io {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> PointCloud {
        let points = vec![Point3::new(1.5, -2.25, 3.0), Point3::new(0.1, 0.2, 0.3)];
        PointCloud::new(points, Some(vec![0.25, 0.75])).unwrap()
    }

    fn err(text: &[u8]) -> String {
        parse_ply(text, "t.ply").unwrap_err().to_string()
    }

    #[test]
    fn binary_round_trip_double_and_float() {
        let c = cloud();
        assert_eq!(
            parse_ply(&encode_ply(&c, CoordinateType::Float64), "m").unwrap(),
            c
        );
        let f = parse_ply(&encode_ply(&c, CoordinateType::Float32), "m").unwrap();
        assert_eq!(f.points[1].x, f64::from(0.1f32));
        assert_eq!(f.confidence, c.confidence);
        let none = PointCloud::new(c.points.clone(), None).unwrap();
        assert_eq!(
            parse_ply(&encode_ply(&none, CoordinateType::Float64), "m").unwrap(),
            none
        );
    }

    #[test]
    fn ascii_with_extra_properties_and_faces() {
        let text = b"ply\r\nformat ascii 1.0\r\ncomment hi\r\nelement camera 1\r\nproperty list uchar float k\r\n\
element vertex 2\r\nproperty uchar red\r\nproperty int x\r\nproperty double y\r\nproperty float z\r\n\
property list uchar int idx\r\nproperty ushort confidence\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\n\
end_header\r\n2 0.5 0.25\r\n7 1 -2.5 0.1 2 5 6 300\r\n8 -4 1e3 2.5 0 9\r\n3 0 1 2\r\n";
        let c = parse_ply(text, "a.ply").unwrap();
        assert_eq!(
            c.points,
            vec![
                Point3::new(1.0, -2.5, f64::from(0.1f32)),
                Point3::new(-4.0, 1000.0, 2.5)
            ]
        );
        assert_eq!(c.confidence, Some(vec![300.0, 9.0]));
    }

    #[test]
    fn binary_skips_lists_and_other_elements() {
        let mut data = b"ply\nformat binary_little_endian 1.0\nelement meta 2\nproperty list uchar short v\n\
element vertex 2\nproperty float x\nproperty list uchar uint n\nproperty float y\nproperty float z\nend_header\n".to_vec();
        data.extend_from_slice(&[1, 5, 0]); // meta 0: one short
        data.extend_from_slice(&[2, 1, 0, 2, 0]); // meta 1: two shorts
        for (v, n) in [(1.0f32, 1u8), (4.0, 0)] {
            data.extend_from_slice(&v.to_le_bytes());
            data.push(n);
            data.extend(std::iter::repeat_n(9u8, 4 * usize::from(n)));
            data.extend_from_slice(&(v + 1.0).to_le_bytes());
            data.extend_from_slice(&(v + 2.0).to_le_bytes());
        }
        let c = parse_ply(&data, "b.ply").unwrap();
        assert_eq!(
            c.points,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(c.confidence, None);
        data.pop();
        assert!(
            err(&data).contains("truncated in element 'vertex' record 1"),
            "{}",
            err(&data)
        );
    }

    #[test]
    fn clear_errors() {
        assert!(err(b"hello").contains("t.ply: not a PLY file"));
        assert!(err(b"ply\nformat binary_big_endian 1.0\nend_header\n").contains("big_endian"));
        assert!(
            err(b"ply\nformat ascii 1.0\nelement face 0\nend_header\n").contains("no 'vertex'")
        );
        let zero = b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        assert!(err(zero).contains("zero vertices"));
        let no_z = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n";
        assert!(err(no_z).contains("no scalar property 'z'"));
        let short = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4      \n";
        assert!(err(short).contains("truncated in element 'vertex' record 1 of 2"));
        let shorter = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4\n";
        assert!(err(shorter).contains("claims 2 records of at least 6 bytes each, but only 8"));
        let bad = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 a 3\n";
        assert!(err(bad).contains("bad value 'a' for property 'y'"));
        assert!(err(b"ply\nformat ascii 1.0\nelement vertex 1\n").contains("end_header"));
        assert!(
            err(b"ply\nformat ascii 1.0\nproperty float x\nend_header\n")
                .contains("before any element")
        );
        let missing = read_ply(Path::new("/nonexistent/cloud.ply"))
            .unwrap_err()
            .to_string();
        assert!(missing.contains("/nonexistent/cloud.ply"), "{missing}");
    }

    fn count_error(text: &[u8]) -> (String, usize, usize, usize) {
        match parse_ply(text, "t.ply") {
            Err(PlyError::CountExceedsData {
                element,
                count,
                min_record_bytes,
                available_bytes,
                ..
            }) => (element, count, min_record_bytes, available_bytes),
            other => panic!("expected CountExceedsData, got {other:?}"),
        }
    }

    #[test]
    fn hostile_counts_are_refused_before_allocating() {
        let mut binary = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n\
property float x\nproperty float y\nproperty float z\nend_header\n"
            .to_vec();
        binary.extend_from_slice(&[0; 12]);
        assert_eq!(
            count_error(&binary),
            ("vertex".into(), 1_000_000_000_000, 12, 12)
        );
        let message = err(&binary);
        assert!(
            message.contains("'vertex' claims 1000000000000 records")
                && message.contains("only 12 bytes"),
            "{message}"
        );
        let ascii = b"ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\n\
property float y\nproperty float z\nproperty uchar confidence\nend_header\n1 2 3 4\n";
        assert_eq!(
            count_error(ascii),
            ("vertex".into(), 1_000_000_000_000, 8, 8)
        );
        // A count whose byte total overflows usize.
        let overflow = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty double x\n\
property double y\nproperty double z\nend_header\n",
            usize::MAX / 2
        );
        assert_eq!(count_error(overflow.as_bytes()).1, usize::MAX / 2);
        // An element before the vertices: its records at their smallest (empty lists) must fit
        // along with the vertices'.
        let mut lists = b"ply\nformat binary_little_endian 1.0\nelement meta 4000000000\n\
property list uint int v\nelement vertex 1\nproperty float x\nproperty float y\n\
property float z\nend_header\n"
            .to_vec();
        lists.extend_from_slice(&[0; 16]);
        assert_eq!(count_error(&lists), ("meta".into(), 4_000_000_000, 4, 16));
        let short_vertices = b"ply\nformat ascii 1.0\nelement meta 2\nproperty int a\n\
element vertex 2\nproperty int x\nproperty int y\nproperty int z\nend_header\n5 6 1 2 3\n";
        assert_eq!(count_error(short_vertices), ("vertex".into(), 2, 6, 6));
    }

    #[test]
    fn counts_that_fit_still_read() {
        // Exactly the smallest ASCII text (no newline at the end), records without
        // properties (no text at all, however many), and an unread element after the vertices
        // whose count the data do not hold.
        let text = b"ply\nformat ascii 1.0\nelement marker 1000000000000\nelement vertex 2\n\
property int x\nproperty int y\nproperty int z\nelement face 1000000000000\n\
property list uchar int vertex_indices\nend_header\n1 2 3 4 5 6";
        let c = parse_ply(text, "a.ply").unwrap();
        assert_eq!(
            c.points,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
        );
    }

    #[test]
    fn writes_and_reads_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.ply");
        write_ply(&path, &cloud(), CoordinateType::Float64).unwrap();
        assert_eq!(read_ply(&path).unwrap(), cloud());
    }
}
