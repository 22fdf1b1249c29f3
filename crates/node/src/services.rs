//! The node's ROS 2 services (method.md §3.2), served through ros2-client with the rmw request /
//! reply mapping (`ServiceMapping::Enhanced`, what rmw_fastrtps and rmw_cyclonedds speak):
//!
//! - `~/reinitialize_global_localization` (std_srvs/srv/Empty, nav2_amcl's name): the request
//!   goes to the [`super::worker::Worker`] as [`Control::Reinitialize`]; the response is sent
//!   once the worker has reinitialized the engine, published what that produced and
//!   forgotten the broadcast map -> odom.

use super::error::NodeError;
use super::logger::NodeLogger;
use super::worker::{Control, ControlLink};
use fpl_engine::params::names::{NameError, NodeIdentity, RemapKind, RemapRule, resolve_name};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Message, Name, Node, QosProfile, Server, ServiceMapping, ServiceTypeName};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::oneshot;

/// The unresolved name of the reinitialization service.
pub const REINITIALIZE_SERVICE: &str = "~/reinitialize_global_localization";

/// Depth of the service request and reply queues (rmw's services default).
const SERVICE_DEPTH: usize = 10;

/// `std_srvs/srv/Empty` request. An empty IDL struct is not allowed, so rosidl gives it one
/// `uint8 structure_needs_at_least_one_member` field on the wire.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// Always 0; carries no meaning.
    pub structure_needs_at_least_one_member: u8,
}

impl Message for EmptyRequest {}

/// `std_srvs/srv/Empty` response (one placeholder byte, as the request).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyResponse {
    /// Always 0; carries no meaning.
    pub structure_needs_at_least_one_member: u8,
}

impl Message for EmptyResponse {}

/// The resolved names of the node's services.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// `~/reinitialize_global_localization`.
    pub reinitialize: String,
}

impl ServiceNames {
    /// The names for `node` after the remap `rules` (service and `Any` rules).
    pub fn resolve(node: &NodeIdentity, rules: &[RemapRule]) -> Result<Self, NameError> {
        Ok(Self {
            reinitialize: resolve_name(REINITIALIZE_SERVICE, node, rules, RemapKind::Service)?,
        })
    }
}

/// Reliable, volatile, keep last [`SERVICE_DEPTH`] (rmw's `rmw_qos_profile_services_default`).
pub fn service_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: SERVICE_DEPTH,
        })
}

/// A server of `pkg/srv/ty` on the fully qualified service name `resolved`, with the rmw
/// request / reply mapping and rmw's services QoS.
pub fn server<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut Node,
    resolved: &str,
    pkg: &str,
    ty: &str,
) -> Result<Server<Req, Resp>, NodeError> {
    let name =
        Name::parse(resolved).map_err(|e| NodeError::dds(format!("service {resolved}"), e))?;
    node.create_server::<Req, Resp>(
        ServiceMapping::Enhanced,
        &name,
        &ServiceTypeName::new(pkg, ty),
        service_qos(),
        service_qos(),
    )
    .map_err(|e| NodeError::dds(format!("service {resolved}"), e))
}

/// A server of `pkg/srv/ty` on `resolved` (as [`server`]) and a task on the current
/// `LocalSet` that answers every request with `answer(request)`.
pub fn serve_sync<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut Node,
    resolved: &str,
    (pkg, ty): (&str, &str),
    logger: &Arc<NodeLogger>,
    answer: impl Fn(Req) -> Resp + 'static,
) -> Result<(), NodeError> {
    let server = server::<Req, Resp>(node, resolved, pkg, ty)?;
    let service = resolved.to_string();
    let logger = Arc::clone(logger);
    tokio::task::spawn_local(async move {
        loop {
            match server.async_receive_request().await {
                Ok((id, request)) => {
                    let response = answer(request);
                    if let Err(e) = server.async_send_response(id, response).await {
                        logger.warn(&format!("{service}: response not sent: {e:?}"));
                    }
                }
                Err(e) => {
                    logger.warn(&format!("{service}: request skipped: {e:?}"));
                    tokio::time::sleep(Duration::from_millis(1)).await;
                }
            }
        }
    });
    Ok(())
}

/// Creates the services on `node` and one task per service (on the current `LocalSet`), which hands each
/// request to the worker through `controls` and answers when the worker is done.
pub fn serve_all(
    node: &mut Node,
    names: &ServiceNames,
    controls: &ControlLink,
    logger: &Arc<NodeLogger>,
) -> Result<(), NodeError> {
    let server: Server<EmptyRequest, EmptyResponse> =
        server(node, &names.reinitialize, "std_srvs", "Empty")?;
    let controls = controls.clone();
    let logger = Arc::clone(logger);
    let service = names.reinitialize.clone();
    tokio::task::spawn_local(async move {
        loop {
            let request_id = match server.async_receive_request().await {
                Ok((id, _request)) => id,
                Err(e) => {
                    logger.warn(&format!("{service}: request skipped: {e:?}"));
                    tokio::time::sleep(Duration::from_millis(1)).await;
                    continue;
                }
            };
            let (done_tx, done_rx) = oneshot::channel();
            if controls.send(Control::Reinitialize(done_tx)).is_err() {
                logger.warn(&format!(
                    "{service}: the node is not configured: nothing to reinitialize"
                ));
                if let Err(e) = server
                    .async_send_response(request_id, EmptyResponse::default())
                    .await
                {
                    logger.warn(&format!("{service}: response not sent: {e:?}"));
                }
                continue;
            }
            if done_rx.await.is_err() {
                logger.warn(&format!(
                    "{service}: the engine stopped before reinitializing"
                ));
                continue;
            }
            if let Err(e) = server
                .async_send_response(request_id, EmptyResponse::default())
                .await
            {
                logger.warn(&format!("{service}: response not sent: {e:?}"));
            }
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_msgs::cdr;

    #[test]
    fn names_resolve_under_the_node_and_follow_service_remaps() {
        let node = NodeIdentity::new("floorplan_localizer", "/").unwrap();
        let names = ServiceNames::resolve(&node, &[]).unwrap();
        assert_eq!(
            names.reinitialize,
            "/floorplan_localizer/reinitialize_global_localization"
        );
        let node = NodeIdentity::new("loc", "/robot1").unwrap();
        let topic_only = RemapRule {
            node: None,
            from: "~/reinitialize_global_localization".into(),
            to: "/elsewhere".into(),
            kind: RemapKind::Topic,
        };
        let names = ServiceNames::resolve(&node, std::slice::from_ref(&topic_only)).unwrap();
        assert_eq!(
            names.reinitialize,
            "/robot1/loc/reinitialize_global_localization"
        );
        let service = RemapRule {
            kind: RemapKind::Service,
            ..topic_only
        };
        assert_eq!(
            ServiceNames::resolve(&node, &[service])
                .unwrap()
                .reinitialize,
            "/elsewhere"
        );
    }

    #[test]
    fn empty_request_and_response_are_one_byte_on_the_wire() {
        // Encapsulation header (4 bytes) + the uint8 placeholder.
        let bytes = cdr::encode(&EmptyRequest::default()).unwrap();
        assert_eq!(bytes.len(), 5);
        assert_eq!(bytes[4], 0);
        let back: EmptyResponse = cdr::decode(&bytes).unwrap();
        assert_eq!(back, EmptyResponse::default());
    }

    #[test]
    fn dds_topic_names_are_the_rmw_ones() {
        let name = Name::parse("/robot1/loc/reinitialize_global_localization").unwrap();
        let node = ros2_client::NodeName::new("/robot1", "loc").unwrap();
        assert_eq!(
            name.to_dds_name("rq", &node, "Request"),
            "rq/robot1/loc/reinitialize_global_localizationRequest"
        );
        assert_eq!(
            name.to_dds_name("rr", &node, "Reply"),
            "rr/robot1/loc/reinitialize_global_localizationReply"
        );
    }
}
