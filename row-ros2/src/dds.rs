//! The DDS side shared by the node and the simulated world: a participant
//! that stays on loopback when asked, topic names, QoS profiles.

use std::net::{IpAddr, Ipv4Addr};

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use rustdds::DomainParticipantBuilder;

use crate::args::RosArgs;
use crate::msg::RosType;

/// A context on `args`' domain; with `localhost_only` every locator it
/// announces and every multicast it joins is on 127.0.0.1, and peers on the
/// same host are reached over loopback.
pub fn context(args: &RosArgs) -> Result<Context, String> {
    let mut builder = DomainParticipantBuilder::new(args.domain_id);
    if args.localhost_only {
        builder = builder
            .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
            .same_host_loopback(true);
    }
    let participant = builder
        .build()
        .map_err(|e| format!("cannot start DDS on domain {}: {e}", args.domain_id))?;
    Context::from_domain_participant(participant)
        .map_err(|e| format!("cannot start the ROS 2 context: {e}"))
}

/// A node called `name` in the root namespace, without rosout or
/// parameter services.
pub fn node(context: &Context, name: &str) -> Result<Node, String> {
    let name = NodeName::new("/", name).map_err(|e| format!("node name {name:?}: {e:?}"))?;
    context
        .new_node(name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| format!("cannot create the ROS 2 node: {e:?}"))
}

/// An absolute topic name (`/imu/data`) as ros2-client wants it: the
/// namespace `/imu` and the base name `data`.
pub fn name(topic: &str) -> Result<Name, String> {
    let t = topic.trim_end_matches('/');
    let (ns, base) = match t.rsplit_once('/') {
        Some(("", base)) => ("/", base),
        Some((ns, base)) => (ns, base),
        None => ("/", t),
    };
    Name::new(ns, base).map_err(|e| format!("topic name {topic:?}: {e:?}"))
}

/// The topic `topic` of message type `T` with `qos`.
pub fn topic<T: RosType>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic, String> {
    node.create_topic(
        &name(topic)?,
        MessageTypeName::new(T::PACKAGE, T::NAME),
        qos,
    )
    .map_err(|e| format!("cannot create topic {topic}: {e:?}"))
}

/// Sensor data: best effort, keep the last `depth`.
pub fn sensor_qos(depth: usize) -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Commands and reports: reliable, keep the last `depth`.
pub fn reliable_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// `/tf_static`: reliable and transient local, so a late reader still gets
/// what was published once at start.
pub fn latched_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 100 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_topics_split_into_namespace_and_base() {
        assert_eq!(name("/imu/data").unwrap().to_string(), "/imu/data");
        assert_eq!(name("/scan").unwrap().to_string(), "/scan");
        assert_eq!(
            name("/row_follow/estimate").unwrap().to_string(),
            "/row_follow/estimate"
        );
    }
}
