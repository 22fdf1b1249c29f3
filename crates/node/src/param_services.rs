//! The parameter services of rcl (`~/get_parameters`, `~/get_parameter_types`,
//! `~/set_parameters`, `~/set_parameters_atomically`, `~/list_parameters`,
//! `~/describe_parameters`), served here rather than by ros2-client so that `describe` answers
//! with each parameter's doc line, range and read-only flag ([`super::parameters::descriptor`]).
//! Values live in ros2-client's store (declared at start); a set goes through
//! `Node::set_parameter`, so the [`super::parameters::ParamGate`] validates it and
//! `/parameter_events` reports it.

use super::error::NodeError;
use super::logger::NodeLogger;
use super::parameters::describe;
use super::services::serve_sync;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Node, ParameterValue};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;

/// The node, shared by the tasks of one thread (borrowed only between awaits).
pub type SharedNode = Rc<RefCell<Node>>;

/// rcl_interfaces' "every level" depth of `list_parameters`.
const DEPTH_RECURSIVE: u64 = 0;

/// Creates the six services under the node's fully qualified name `fqn` and their tasks.
pub fn serve(node: &SharedNode, fqn: &str, logger: &Arc<NodeLogger>) -> Result<(), NodeError> {
    let name = |service: &str| format!("{}/{service}", fqn.trim_end_matches('/'));
    let ty = |t| ("rcl_interfaces", t);
    let mut n = node.borrow_mut();

    let shared = Rc::clone(node);
    serve_sync(
        &mut n,
        &name("get_parameters"),
        ty("GetParameters"),
        logger,
        move |req: GetParametersRequest| {
            let n = shared.borrow();
            GetParametersResponse {
                values: req.names.iter().map(|k| value_of(&n, k).into()).collect(),
            }
        },
    )?;

    let shared = Rc::clone(node);
    serve_sync(
        &mut n,
        &name("get_parameter_types"),
        ty("GetParameterTypes"),
        logger,
        move |req: GetParameterTypesRequest| {
            let n = shared.borrow();
            GetParameterTypesResponse {
                values: req
                    .names
                    .iter()
                    .map(|k| raw::ParameterValue::from(value_of(&n, k)).ptype)
                    .collect(),
            }
        },
    )?;

    let shared = Rc::clone(node);
    serve_sync(
        &mut n,
        &name("set_parameters"),
        ty("SetParameters"),
        logger,
        move |req: SetParametersRequest| {
            let n = shared.borrow();
            SetParametersResponse {
                results: req
                    .parameter
                    .into_iter()
                    .map(|p| result(n.set_parameter(&p.name, p.value.into())))
                    .collect(),
            }
        },
    )?;

    let shared = Rc::clone(node);
    serve_sync(
        &mut n,
        &name("set_parameters_atomically"),
        ty("SetParametersAtomically"),
        logger,
        move |req: SetParametersRequest| SetParametersAtomicallyResponse {
            result: result(set_atomically(&shared.borrow(), req.parameter)),
        },
    )?;

    let shared = Rc::clone(node);
    serve_sync(
        &mut n,
        &name("list_parameters"),
        ty("ListParameters"),
        logger,
        move |req: ListParametersRequest| ListParametersResponse {
            result: list(&shared.borrow().list_parameters(), &req.prefixes, req.depth),
        },
    )?;

    serve_sync(
        &mut n,
        &name("describe_parameters"),
        ty("DescribeParameters"),
        logger,
        |req: DescribeParametersRequest| DescribeParametersResponse {
            values: describe(&req.names),
        },
    )
}

/// The value of `name`, `NotSet` when the node has no such parameter.
fn value_of(node: &Node, name: &str) -> ParameterValue {
    node.get_parameter(name).unwrap_or(ParameterValue::NotSet)
}

fn result(r: Result<(), String>) -> raw::SetParametersResult {
    match r {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

/// All of `params` or none: each is set in order; on the first refusal the ones already
/// set get their old values back.
fn set_atomically(node: &Node, params: Vec<raw::Parameter>) -> Result<(), String> {
    let mut done: Vec<(String, ParameterValue)> = Vec::new();
    for p in params {
        let old = node
            .get_parameter(&p.name)
            .unwrap_or(ParameterValue::NotSet);
        if let Err(reason) = node.set_parameter(&p.name, p.value.into()) {
            for (name, value) in done.into_iter().rev() {
                let _ = node.set_parameter(&name, value);
            }
            return Err(format!("{}: {reason}", p.name));
        }
        done.push((p.name, old));
    }
    Ok(())
}

/// rclcpp's `list_parameters`: with no prefixes, the names with fewer than `depth` dots
/// (0 = all); otherwise the names equal to a prefix or under `prefix.` within `depth` more
/// levels. `prefixes` of the answer are the listed names' namespaces.
pub fn list(names: &[String], prefixes: &[String], depth: u64) -> ListParametersResult {
    let within = |s: &str| depth == DEPTH_RECURSIVE || (s.matches('.').count() as u64) < depth;
    let mut out = ListParametersResult {
        names: vec![],
        prefixes: vec![],
    };
    for name in names {
        let all = prefixes.is_empty() && within(name);
        let under = prefixes.iter().any(|prefix| {
            name == prefix
                || name
                    .strip_prefix(prefix.as_str())
                    .and_then(|rest| rest.strip_prefix('.'))
                    .is_some_and(|rest| within(&format!(".{rest}")))
        });
        if all || under {
            out.names.push(name.clone());
            if let Some((namespace, _)) = name.rsplit_once('.')
                && !out.prefixes.iter().any(|p| p == namespace)
            {
                out.prefixes.push(namespace.to_string());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listing_follows_prefixes_and_depth_as_rclcpp() {
        let names: Vec<String> = [
            "use_sim_time",
            "chunk.max_views",
            "chunk.min_views",
            "a.b.c",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let all = list(&names, &[], DEPTH_RECURSIVE);
        assert_eq!(all.names.len(), 4);
        assert_eq!(all.prefixes, vec!["chunk".to_string(), "a.b".to_string()]);
        assert_eq!(list(&names, &[], 1).names, vec!["use_sim_time".to_string()]);
        // rclcpp counts the separator after the prefix too.
        assert!(list(&names, &["chunk".to_string()], 1).names.is_empty());
        let chunk = list(&names, &["chunk".to_string()], 2);
        assert_eq!(
            chunk.names,
            vec!["chunk.max_views".to_string(), "chunk.min_views".to_string()]
        );
        assert!(list(&names, &["a".to_string()], 2).names.is_empty());
        assert_eq!(
            list(&names, &["a".to_string()], 3).names,
            vec!["a.b.c".to_string()]
        );
    }
}
