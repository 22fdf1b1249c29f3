//! The node's parameter tree (method.md §3.3, 3.4): one typed struct composed of the groups their
//! owners declare (`density.*` and `ransac.*` in fpl_core, `reconstruction.*`, `matcher.*`,
//! `tracker.*` in their stage crates, the engine's and the node's own groups in [`groups`]).
//!
//! Each group is declared once with its defaults and ranges ([`fpl_core::param_group!`]);
//! `Default` is `config/floorplan_localizer.yaml`. Values come from ROS 2 params files' text
//! ([`mod@file`]) and `-p name:=value` overrides, applied in order by the caller (the setup of
//! the node and `replay` reads the files), then [`Params::validate`] checks every group's
//! ranges and rules and the rules across groups once, at the end, naming the parameter. Every
//! parameter is reachable by its dotted name, with a "did you mean" for typos, and
//! [`Params::descriptors`] lists name, type, default, range and doc (`--help`, `ros2 param`).
//! STYLE: "Errors and configuration". [`names`] resolves topic names.

pub mod choices;
pub mod error;
pub mod file;
mod groups;
pub mod names;
mod suggest;
mod validate;
pub mod value;

pub use choices::{GravitySource, MatcherBackend, OnnxDevice, ReconstructionBackend, TfMode};
pub use error::ParamsError;
pub use fpl_core::density::DensityParams;
pub use fpl_core::params::{ParamError, Range};
pub use fpl_core::ransac::RansacParams;
pub use fpl_matcher::MatcherParams;
pub use fpl_reconstruction::ReconstructionParams;
pub use fpl_tracking::TrackingParams;
pub use groups::{
    AlignmentParams, ChunkParams, DdsParams, FloorplanParams, FrameParams, GravityParams,
    LifecycleParams, MAX_VIEWS_PER_CHUNK, OnnxParams, PublishParams, QueueParams, TfParams,
    TopicParams,
};
pub use value::ParamValue;

use file::ParamsFile;
use fpl_core::params::{FieldInfo, ParamGroup, SetError, group_check_range, set_typed};
use serde::{Deserialize, Serialize};
use value::ParamField;

/// The node name params files are matched against when none is given.
pub const DEFAULT_NODE_NAME: &str = "/floorplan_localizer";

/// One parameter as listed: dotted name, type, default and doc line.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDescriptor {
    /// Dotted name (`chunk.max_views`).
    pub name: String,
    /// The expected type (`integer (>= 0)`, `string (depth | pi3 | vggt)`).
    pub type_name: &'static str,
    /// The built-in default.
    pub default: ParamValue,
    /// The allowed values of a numeric parameter.
    pub range: Option<Range>,
    /// One line saying what it does.
    pub doc: String,
}

/// Declares [`Params`]: its groups, its top-level scalars and the by-name dispatch.
macro_rules! params_root {
    (
        groups { $( $(#[doc = $gdoc:literal])+ $group:ident : $gty:ty, )+ }
        scalars { $( $(#[doc = $sdoc:literal])+ $scalar:ident : $sty:ty = $sdefault:expr $(=> $srange:expr)?, )+ }
    ) => {
        /// Every parameter of the node (method.md §3.3), grouped as the params file nests them.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct Params {
            $( $(#[doc = $gdoc])+ pub $group: $gty, )+
            $( $(#[doc = $sdoc])+ pub $scalar: $sty, )+
        }

        impl Default for Params {
            fn default() -> Self {
                Self {
                    $( $group: <$gty>::default(), )+
                    $( $scalar: $sdefault, )+
                }
            }
        }

        impl Params {
            /// The groups with their fields, in declaration order.
            const GROUPS: &'static [(&'static str, &'static [FieldInfo])] =
                &[ $( (stringify!($group), <$gty>::FIELDS), )+ ];

            /// The top-level parameters.
            const SCALARS: &'static [FieldInfo] = &[
                $( FieldInfo {
                    name: stringify!($scalar),
                    type_name: <$sty as ParamField>::TYPE,
                    doc: concat!($($sdoc),+),
                    range: fpl_core::param_group!(@range $($srange)?),
                }, )+
            ];

            /// Every group's ranges and rules, then the scalars' ranges; the first broken one,
            /// under its dotted name.
            fn validate_groups(&self) -> Result<(), ParamError> {
                $( self.$group.validate().map_err(|e| e.in_group(stringify!($group)))?; )+
                $( group_check_range(
                    stringify!($scalar),
                    &self.$scalar,
                    fpl_core::param_group!(@range $($srange)?),
                )?; )+
                Ok(())
            }

            /// The value of a dotted name, `None` when there is no such parameter.
            fn lookup(&self, name: &str) -> Option<ParamValue> {
                match name.split_once('.') {
                    $( Some((stringify!($group), field)) => self.$group.get_field(field), )+
                    $( None if name == stringify!($scalar) => Some(self.$scalar.to_param()), )+
                    _ => None,
                }
            }

            /// Stores a value by dotted name.
            fn store(&mut self, name: &str, value: &ParamValue) -> Result<(), SetError> {
                match name.split_once('.') {
                    $( Some((stringify!($group), field)) => self.$group.set_field(field, value), )+
                    $( None if name == stringify!($scalar) => set_typed(&mut self.$scalar, value), )+
                    _ => Err(SetError::Unknown),
                }
            }
        }
    };
}

params_root! {
    groups {
        /// Frame ids.
        frames: FrameParams,
        /// Input topic names.
        topics: TopicParams,
        /// The floorplan drawing.
        floorplan: FloorplanParams,
        /// The 3D reconstruction backend.
        reconstruction: ReconstructionParams,
        /// The gravity source.
        gravity: GravityParams,
        /// The correspondence matcher.
        matcher: MatcherParams,
        /// ONNX Runtime for the learned backends.
        onnx: OnnxParams,
        /// The Sim(2) alignment and chunk rejection.
        alignment: AlignmentParams,
        /// Localization over time.
        tracker: TrackingParams,
        /// Chunking of the view stream.
        chunk: ChunkParams,
        /// Density-map constants.
        density: DensityParams,
        /// The Sim(2) RANSAC.
        ransac: RansacParams,
        /// The TF buffer.
        tf: TfParams,
        /// The live node's input queues.
        queue: QueueParams,
        /// The live node's optional outputs.
        publish: PublishParams,
        /// The live node's DDS participant.
        dds: DdsParams,
        /// The managed-node state machine.
        lifecycle: LifecycleParams,
    }
    scalars {
        /// Seed from which every random choice derives (replay is reproducible).
        random_seed: u64 = 0 => Range::closed(0.0, u64::MAX as f64),
        /// Take time from /clock (rosgraph_msgs/Clock) instead of the wall clock.
        use_sim_time: bool = false,
        /// Seconds map -> odom is future-dated by (nav2_amcl's transform_tolerance).
        transform_tolerance: f64 = 0.1 => Range::closed(0.0, 10.0),
        /// Hz at which the latest map -> odom is republished between chunks; 0 = only per chunk.
        tf_publish_rate: f64 = 10.0 => Range::closed(0.0, 1000.0),
        /// Transform broadcast: map_odom (REP-105), none (fuse floorplan_pose), map_base (no odometry).
        tf_mode: TfMode = TfMode::MapOdom,
        /// Hz of /diagnostics from the live node.
        diagnostics_rate: f64 = 1.0 => Range::above(0.0, 100.0),
    }
}

impl Params {
    /// Every parameter with its type, default and doc, in declaration order.
    pub fn descriptors() -> Vec<ParamDescriptor> {
        let defaults = Self::default();
        let grouped = Self::GROUPS.iter().flat_map(|(group, fields)| {
            fields
                .iter()
                .map(move |f| (format!("{group}.{}", f.name), f))
        });
        let scalars = Self::SCALARS.iter().map(|f| (f.name.to_string(), f));
        grouped
            .chain(scalars)
            .filter_map(|(name, field)| {
                let default = defaults.lookup(&name)?;
                Some(ParamDescriptor {
                    name,
                    type_name: field.type_name,
                    default,
                    range: field.range,
                    doc: field.doc.trim().to_string(),
                })
            })
            .collect()
    }

    /// Every dotted parameter name.
    pub fn names() -> Vec<String> {
        Self::descriptors().into_iter().map(|d| d.name).collect()
    }

    /// The unknown-name error for `name`, with the closest known name.
    fn unknown(name: &str) -> ParamsError {
        let names = Self::names();
        ParamsError::UnknownParameter {
            name: name.to_string(),
            suggestion: suggest::closest(name, names.iter().map(String::as_str))
                .map(str::to_string),
        }
    }

    /// The value of the parameter `name`.
    pub fn get(&self, name: &str) -> Result<ParamValue, ParamsError> {
        self.lookup(name).ok_or_else(|| Self::unknown(name))
    }

    /// Sets the parameter `name` (no range checks: call [`Params::validate`] when done).
    pub fn set(&mut self, name: &str, value: &ParamValue) -> Result<(), ParamsError> {
        self.store(name, value).map_err(|err| match err {
            SetError::Unknown => Self::unknown(name),
            SetError::WrongType(expected)
                if is_non_finite(value) && expected.contains("double") =>
            {
                ParamsError::Invalid {
                    name: name.to_string(),
                    value: value.to_string(),
                    reason: "must be a finite number".to_string(),
                }
            }
            SetError::WrongType(expected) => ParamsError::WrongType {
                name: name.to_string(),
                expected,
                got_type: value.type_name(),
                got: value.to_string(),
            },
        })
    }

    /// Applies `name:=value` (the value in YAML scalar syntax, as `-p` takes it); returns the
    /// name set.
    pub fn apply_override(&mut self, text: &str) -> Result<String, ParamsError> {
        let Some((name, value_text)) = text.split_once(":=") else {
            return Err(ParamsError::BadOverride {
                text: text.to_string(),
                reason: "expected `name:=value`".to_string(),
            });
        };
        let value = value::parse_yaml(value_text).map_err(|reason| ParamsError::BadOverride {
            text: text.to_string(),
            reason,
        })?;
        let name = name.trim();
        self.set(name, &value)?;
        Ok(name.to_string())
    }

    /// The defaults overlaid with the sections of `text` that apply to `node_name`
    /// (`floorplan_localizer`, `/robot1/floorplan_localizer`). Not validated.
    pub fn from_yaml_str(text: &str, node_name: &str) -> Result<Self, ParamsError> {
        let mut params = Self::default();
        params.apply_yaml_str(text, node_name, "<string>")?;
        Ok(params)
    }

    /// Overlays the sections of a params file's text that apply to `node_name`; returns the
    /// names set, in file order.
    pub fn apply_yaml_str(
        &mut self,
        text: &str,
        node_name: &str,
        origin: &str,
    ) -> Result<Vec<String>, ParamsError> {
        let file = ParamsFile::parse(text, origin)?;
        let mut names = Vec::new();
        for (name, value) in file.values_for(node_name)? {
            self.set(&name, &value)
                .map_err(|err| in_file(origin, err))?;
            names.push(name);
        }
        Ok(names)
    }

    /// The parameters as a params file for `node_name`, one `name: value  # doc` per line.
    pub fn to_yaml(&self, node_name: &str) -> String {
        let mut text = format!("{node_name}:\n  ros__parameters:\n");
        let mut current_group = String::new();
        for d in Self::descriptors() {
            let value = self.lookup(&d.name).unwrap_or(d.default);
            let (indent, key) = match d.name.split_once('.') {
                Some((group, field)) => {
                    if group != current_group {
                        text.push_str(&format!("    {group}:\n"));
                        current_group = group.to_string();
                    }
                    ("      ", field)
                }
                None => ("    ", d.name.as_str()),
            };
            text.push_str(&format!("{indent}{key}: {value}  # {}\n", d.doc));
        }
        text
    }
}

/// YAML's spellings of NaN and the infinities, which reach a parameter as strings.
fn is_non_finite(value: &ParamValue) -> bool {
    let ParamValue::String(s) = value else {
        return false;
    };
    let s = s.trim().trim_start_matches(['+', '-']).to_ascii_lowercase();
    matches!(s.as_str(), ".nan" | ".inf" | "nan" | "inf" | "infinity")
}

/// Prefixes a name-level error with the file it came from.
fn in_file(origin: &str, err: ParamsError) -> ParamsError {
    match err {
        ParamsError::UnknownParameter { .. }
        | ParamsError::WrongType { .. }
        | ParamsError::Invalid { .. } => ParamsError::InFile {
            origin: origin.to_string(),
            error: Box::new(err),
        },
        other => other,
    }
}

#[cfg(test)]
mod tests;
