//! `~/hypotheses_markers` (`publish.hypotheses_markers`): each place the belief holds, as RViz
//! draws it: an arrow at the robot's pose under that place, as long and as opaque as the place
//! is probable, and its mass as text above it. The leader is green, the others orange. Each
//! array starts with DELETEALL, so places that are gone disappear.

use fpl_msgs::geometry_msgs::{PoseArray, Vector3};
use fpl_msgs::std_msgs::ColorRGBA;
use fpl_msgs::visualization_msgs::{Marker, MarkerArray};

/// The unresolved name of the markers topic.
pub const MARKERS_TOPIC: &str = "~/hypotheses_markers";

/// The markers' namespace.
pub const NAMESPACE: &str = "hypotheses";

/// Arrow length of a place with no mass, metres ...
const MIN_ARROW_M: f64 = 0.3;
/// ... and the extra length of one holding all of it.
const MASS_ARROW_M: f64 = 1.2;

/// The markers of the places `hypotheses` with their `masses` (same order, best first).
pub fn hypothesis_markers(hypotheses: &PoseArray, masses: &[f64]) -> MarkerArray {
    let header = hypotheses.header.clone();
    let mut markers = vec![Marker {
        header: header.clone(),
        ns: NAMESPACE.into(),
        action: Marker::DELETEALL,
        ..Marker::default()
    }];
    for (k, (pose, &mass)) in hypotheses.poses.iter().zip(masses).enumerate() {
        let mass = if mass.is_finite() {
            mass.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (r, g) = if k == 0 { (0.1, 0.8) } else { (1.0, 0.55) };
        let color = ColorRGBA {
            r,
            g,
            b: 0.1,
            a: (0.3 + 0.7 * mass) as f32,
        };
        let id = i32::try_from(2 * k).unwrap_or(i32::MAX - 1);
        markers.push(Marker {
            header: header.clone(),
            ns: NAMESPACE.into(),
            id,
            kind: Marker::ARROW,
            action: Marker::ADD,
            pose: *pose,
            scale: Vector3 {
                x: MIN_ARROW_M + MASS_ARROW_M * mass,
                y: 0.08,
                z: 0.08,
            },
            color,
            ..Marker::default()
        });
        let mut above = *pose;
        above.position.z += 0.5;
        markers.push(Marker {
            header: header.clone(),
            ns: NAMESPACE.into(),
            id: id + 1,
            kind: Marker::TEXT_VIEW_FACING,
            action: Marker::ADD,
            pose: above,
            scale: Vector3 {
                x: 0.0,
                y: 0.0,
                z: 0.3,
            },
            color: ColorRGBA { a: 1.0, ..color },
            text: format!("{:.0}%", 100.0 * mass),
            ..Marker::default()
        });
    }
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_msgs::geometry_msgs::Pose;

    #[test]
    fn each_place_is_an_arrow_and_its_mass_and_old_ones_are_cleared() {
        let mut poses = PoseArray::default();
        poses.header.frame_id = "map".into();
        for k in 0..2 {
            let mut p = Pose::default();
            p.position.x = f64::from(k);
            poses.poses.push(p);
        }
        let m = hypothesis_markers(&poses, &[0.75, f64::NAN]);
        assert_eq!(m.markers.len(), 5);
        assert_eq!(m.markers[0].action, Marker::DELETEALL);
        let (arrow, text) = (&m.markers[1], &m.markers[2]);
        assert_eq!((arrow.kind, arrow.id), (Marker::ARROW, 0));
        assert!((arrow.scale.x - (MIN_ARROW_M + 0.75 * MASS_ARROW_M)).abs() < 1e-12);
        assert_eq!(
            (text.kind, text.id, text.text.as_str()),
            (Marker::TEXT_VIEW_FACING, 1, "75%")
        );
        assert_eq!(
            m.markers[3].scale.x, MIN_ARROW_M,
            "a NaN mass draws as none"
        );
        assert_eq!(m.markers[4].text, "0%");
        assert!(m.markers.iter().all(|k| k.header.frame_id == "map"));
        assert_eq!(
            hypothesis_markers(&PoseArray::default(), &[]).markers.len(),
            1
        );
    }
}
