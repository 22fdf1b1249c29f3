//! The node's DDS entities: one participant and one ros2-client Context per
//! node (two nodes in one Context do not see each other, method.md §5), restricted to 127.0.0.1
//! when `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` or `dds.only_loopback` (method.md §5: rustdds
//! announces on every interface otherwise), on the domain of `ROS_DOMAIN_ID`; topics named
//! `rt/<resolved name>` with the DDS type names of [`fpl_msgs`].

use super::error::NodeError;
use super::qos::profile;
use fpl_engine::params::names::NodeIdentity;
use fpl_msgs::RosMessage;
use fpl_msgs::qos::TopicQos;
use ros2_client::{Context, MessageTypeName, Node, NodeName, NodeOptions, Publisher, Subscription};
use rustdds::DomainParticipantBuilder;
use std::net::{IpAddr, Ipv4Addr};

/// The environment variable of ROS 2 Iron+ that limits discovery.
pub const DISCOVERY_RANGE_ENV: &str = "ROS_AUTOMATIC_DISCOVERY_RANGE";

/// Whether the participant must stay on loopback.
pub fn loopback_only(param: bool, discovery_range: Option<&str>) -> bool {
    param || discovery_range.is_some_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"))
}

/// A Context on `domain_id`, on loopback only when `loopback`.
pub fn context(domain_id: u32, loopback: bool) -> Result<Context, NodeError> {
    let domain = u16::try_from(domain_id).map_err(|e| NodeError::dds("domain id", e))?;
    let mut builder = DomainParticipantBuilder::new(domain);
    if loopback {
        builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
    }
    let participant = builder
        .build()
        .map_err(|e| NodeError::dds("participant", e))?;
    Context::from_domain_participant(participant).map_err(|e| NodeError::dds("context", e))
}

/// A ros2-client node for `identity`.
pub fn node(
    context: &Context,
    identity: &NodeIdentity,
    options: NodeOptions,
) -> Result<Node, NodeError> {
    let name = NodeName::new(&identity.namespace, &identity.name)
        .map_err(|e| NodeError::dds("node name", e))?;
    context
        .new_node(name, options)
        .map_err(|e| NodeError::dds("node", e))
}

/// The ros2-client type name of `M` (`pkg/msg/Type`).
pub fn type_name<M: RosMessage>() -> MessageTypeName {
    let package = M::ROS_NAME.split('/').next().unwrap_or_default();
    let name = M::ROS_NAME.rsplit('/').next().unwrap_or_default();
    MessageTypeName::new(package, name)
}

/// `rt/<name>` for a fully qualified topic name.
pub fn dds_topic_name(resolved: &str) -> String {
    format!("rt{resolved}")
}

/// A publisher of `M` on the resolved topic `name`.
pub fn publisher<M: RosMessage>(
    context: &Context,
    node: &mut Node,
    name: &str,
    qos: &TopicQos,
) -> Result<Publisher<M>, NodeError> {
    let profile = profile(qos);
    let topic = context
        .create_topic(dds_topic_name(name), type_name::<M>(), &profile)
        .map_err(|e| NodeError::dds(format!("topic {name}"), e))?;
    node.create_publisher(&topic, Some(profile))
        .map_err(|e| NodeError::dds(format!("publisher {name}"), e))
}

/// A subscription of `M` on the resolved topic `name`.
pub fn subscription<M: RosMessage + 'static>(
    context: &Context,
    node: &mut Node,
    name: &str,
    qos: &TopicQos,
) -> Result<Subscription<M>, NodeError> {
    let profile = profile(qos);
    let topic = context
        .create_topic(dds_topic_name(name), type_name::<M>(), &profile)
        .map_err(|e| NodeError::dds(format!("topic {name}"), e))?;
    node.create_subscription(&topic, Some(profile))
        .map_err(|e| NodeError::dds(format!("subscription {name}"), e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_msgs::sensor_msgs::Image;

    #[test]
    fn names_and_loopback_rules() {
        assert_eq!(type_name::<Image>().dds_msg_type(), Image::DDS_NAME);
        assert_eq!(
            dds_topic_name("/robot1/floorplan_pose"),
            "rt/robot1/floorplan_pose"
        );
        assert!(loopback_only(false, Some("LOCALHOST")));
        assert!(loopback_only(false, Some("localhost")));
        assert!(!loopback_only(false, Some("SUBNET")));
        assert!(!loopback_only(false, None));
        assert!(loopback_only(true, None));
    }
}
