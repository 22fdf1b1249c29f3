//! Helpers of the DDS tests (tests/node_dds.rs): the node binary as a child process, a
//! ros2-client peer with its own Context (one per node, method.md §5), polling helpers, parameter
//! and other service calls, and the guard that refuses to open DDS outside a loopback-only network
//! namespace.

#![allow(dead_code)]

use fpl_io::bag::TopicQos;
use fpl_msgs::RosMessage;
use fpl_msgs::diagnostic_msgs::DiagnosticArray;
use fpl_node::dds;
use ros2_client::{Context, Node, NodeName, NodeOptions, Publisher, Subscription};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Fails unless the only network interface is `lo`. Reads `/proc/self/net/dev`, which
/// belongs to this process's network namespace (`/sys/class/net` shows the namespace that
/// mounted sysfs, the host's, even inside `unshare -n`).
pub fn require_loopback_only_namespace() {
    let text = std::fs::read_to_string("/proc/self/net/dev")
        .expect("cannot list network interfaces (/proc/self/net/dev): refusing to open DDS");
    let interfaces: Vec<String> = text
        .lines()
        .skip(2)
        .filter_map(|line| line.split(':').next())
        .map(|name| name.trim().to_string())
        .collect();
    let others: Vec<&String> = interfaces.iter().filter(|n| *n != "lo").collect();
    assert!(
        others.is_empty(),
        "REFUSING to open DDS participants: this process sees network interfaces {others:?}. \
         Run this test with scripts/test_dds.sh, which runs it inside \
         `unshare -n sh -c 'ip link set lo up; ...'` (a loopback-only namespace)."
    );
}

/// The node binary, started with `--ros-args`.
pub struct NodeProcess {
    /// The process.
    pub child: Child,
    /// Its stderr.
    pub log: std::path::PathBuf,
}

impl NodeProcess {
    /// Starts the node with the scene params file, the ground-truth matcher and `extra`.
    pub fn start(dir: &std::path::Path, domain: u32, extra: &[&str]) -> Self {
        let params = dir.join("params.yaml");
        std::fs::write(&params, crate::replay_scene::run().params_yaml()).unwrap();
        let log = dir.join("node.log");
        let mut args = vec![
            "--ros-args".to_string(),
            "--params-file".into(),
            params.display().to_string(),
            "-p".into(),
            "matcher.backend:=ground_truth".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let child = Command::new(env!("CARGO_BIN_EXE_floorplan_localizer"))
            .args(&args)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap();
        Self { child, log }
    }

    /// The log so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// SIGTERM; the exit status and how long it took.
    pub fn terminate(&mut self) -> (std::process::ExitStatus, Duration) {
        let started = Instant::now();
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return (status, started.elapsed());
            }
            if started.elapsed() > Duration::from_secs(5) {
                let _ = self.child.kill();
                panic!("node did not exit on SIGTERM; log:\n{}", self.log_text());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Reliable, volatile, `depth` deep.
pub fn reliable(depth: u32) -> TopicQos {
    TopicQos {
        reliable: true,
        transient_local: false,
        depth,
    }
}

/// A second participant with one node.
pub struct Peer {
    /// Its Context.
    pub context: Context,
    /// Its node.
    pub node: Node,
}

impl Peer {
    /// A peer on `domain`, loopback only.
    pub fn new(domain: u32) -> Self {
        let context = dds::context(domain, true).unwrap();
        let node = context
            .new_node(
                NodeName::new("/", "node_dds_peer").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        Self { context, node }
    }

    /// A publisher.
    pub fn publisher<M: RosMessage>(&mut self, name: &str, qos: TopicQos) -> Publisher<M> {
        dds::publisher(&self.context, &mut self.node, name, &qos).unwrap()
    }

    /// A subscription.
    pub fn subscription<M: RosMessage + 'static>(
        &mut self,
        name: &str,
        qos: TopicQos,
    ) -> Subscription<M> {
        dds::subscription(&self.context, &mut self.node, name, &qos).unwrap()
    }
}

/// Takes everything waiting.
pub fn drain<M: 'static + serde::de::DeserializeOwned>(sub: &Subscription<M>, into: &mut Vec<M>) {
    while let Ok(Some((msg, _))) = sub.take() {
        into.push(msg);
    }
}

/// Waits until `f` is true, draining meanwhile; false on timeout.
pub fn wait_until(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    f()
}

/// The newest value of a diagnostics key.
pub fn diagnostic_value(msgs: &[DiagnosticArray], key: &str) -> Option<String> {
    msgs.iter()
        .rev()
        .flat_map(|m| m.status.iter())
        .flat_map(|s| s.values.iter())
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.clone())
}

/// Calls a parameter service of `/floorplan_localizer`, resending until a response comes.
pub fn call<Req, Resp>(peer: &mut Peer, service: &str, type_name: &str, request: Req) -> Resp
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    call_service(peer, service, "rcl_interfaces", type_name, request)
}

/// Calls the service `/floorplan_localizer/<service>` of type `package/srv/type_name`,
/// resending until a response comes.
pub fn call_service<Req, Resp>(
    peer: &mut Peer,
    service: &str,
    package: &str,
    type_name: &str,
    request: Req,
) -> Resp
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let qos = ros2_client::QosProfile::publisher_default()
        .history(ros2_client::qos::History::KeepLast { depth: 1 });
    let client = peer
        .node
        .create_client::<Req, Resp>(
            ros2_client::ServiceMapping::Enhanced,
            &ros2_client::Name::new("/floorplan_localizer", service).unwrap(),
            &ros2_client::ServiceTypeName::new(package, type_name),
            qos.clone(),
            qos,
        )
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(15);
    while Instant::now() < deadline {
        let id = client.send_request(request.clone()).unwrap();
        let resend = Instant::now() + Duration::from_millis(500);
        while Instant::now() < resend {
            if let Ok(Some((rid, response))) = client.receive_response() {
                if rid == id {
                    return response;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    panic!("no response from {service}");
}

/// `ros2 param set` of one parameter.
pub fn set_param(
    peer: &mut Peer,
    name: &str,
    value: ros2_client::ParameterValue,
) -> ros2_client::parameters::raw::SetParametersResult {
    use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
    let request = SetParametersRequest {
        parameter: vec![ros2_client::parameters::raw::Parameter {
            name: name.into(),
            value: value.into(),
        }],
    };
    let response: SetParametersResponse = call(peer, "set_parameters", "SetParameters", request);
    response.results.into_iter().next().unwrap()
}
