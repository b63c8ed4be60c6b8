//! [`RosNode`]: a `ros2-client` node that knows its resolved names, and
//! creates typed publishers, subscriptions, servers and clients from
//! `ema_msgs` types and suite-relative names.

use ros2_client::{
    Context, MessageTypeName, Node, NodeName, NodeOptions, Publisher, QosProfile, ServiceTypeName,
    Spinner, Subscription,
};

use ema_msgs::{RosService, RosType};

use crate::error::RosError;
use crate::names::NameResolver;
use crate::params::ParameterValue;
use crate::params_file::load_params_file;
use crate::ros_args::RosArgs;
use crate::service::{ServiceClient, ServiceServer, SERVICE_MAPPING};

/// Splits `pkg/kind/Type` into `(pkg, Type)`.
fn split_type(type_name: &str) -> (&str, &str) {
    let mut parts = type_name.split('/');
    let package = parts.next().unwrap_or_default();
    let base = parts.next_back().unwrap_or_default();
    (package, base)
}

/// The RIHS01 type hash of `type_name` (`pkg/msg/Type`, `pkg/srv/Type`),
/// as rosidl computes it, from the `ema_msgs` registry.
fn type_hash(type_name: &str) -> Result<String, RosError> {
    ema_msgs::registry::type_hash(type_name).map_err(|e| RosError::TypeHash {
        type_name: type_name.to_owned(),
        reason: e.to_string(),
    })
}

fn bad_hash(type_name: &str, e: impl std::fmt::Display) -> RosError {
    RosError::TypeHash {
        type_name: type_name.to_owned(),
        reason: e.to_string(),
    }
}

/// The `ros2-client` type name of a message type, with its RIHS01 type
/// hash, which every endpoint of the type announces in discovery (as rmw
/// does since Iron: `ros2 topic info -v` shows it).
pub fn message_type_name<T: RosType>() -> Result<MessageTypeName, RosError> {
    message_type_name_of(T::TYPE_NAME)
}

/// [`message_type_name`] of the message type named `type_name`
/// (`pkg/msg/Type`), for endpoints whose type is known only at run time
/// (the recorder's and player's raw endpoints). Fails for a type that the
/// `ema_msgs` registry does not know.
pub fn message_type_name_of(type_name: &str) -> Result<MessageTypeName, RosError> {
    let (package, base) = split_type(type_name);
    MessageTypeName::new(package, base)
        .with_type_hash(&type_hash(type_name)?)
        .map_err(|e| bad_hash(type_name, e))
}

/// The `ros2-client` type name of a service type, with the RIHS01 hashes
/// of its request and response types (announced on its request and reply
/// endpoints, as rmw_fastrtps does).
pub fn service_type_name<S: RosService>() -> Result<ServiceTypeName, RosError> {
    let (package, base) = split_type(S::TYPE_NAME);
    let request = type_hash(&format!("{}_Request", S::TYPE_NAME))?;
    let response = type_hash(&format!("{}_Response", S::TYPE_NAME))?;
    ServiceTypeName::new(package, base)
        .with_type_hashes(&request, &response)
        .map_err(|e| bad_hash(S::TYPE_NAME, e))
}

/// Node options of the suite: rosout logging on, the six parameter
/// services on (so `ros2 param` works), parameters declared with `params`.
pub fn node_options(params: &[(String, ParameterValue)]) -> NodeOptions {
    params.iter().fold(
        NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(true),
        |options, (name, value)| options.declare_parameter(name, value.clone()),
    )
}

/// `options` with a descriptor for each parameter (see
/// [`crate::params_describe`]), so `describe_parameters` reports them.
pub fn with_descriptors(
    options: NodeOptions,
    descriptors: Vec<ros2_client::parameters::ParameterDescriptor>,
) -> NodeOptions {
    descriptors
        .into_iter()
        .fold(options, NodeOptions::parameter_descriptor)
}

/// The parameter overrides for a node from the command line: every
/// `--params-file` in order, then every `-p` for it, later ones winning;
/// one entry per name, in first-seen order.
pub fn parameter_overrides(
    args: &RosArgs,
    names: &NameResolver,
) -> Result<Vec<(String, ParameterValue)>, RosError> {
    let mut all = Vec::new();
    for file in &args.params_files {
        all.extend(load_params_file(file, &names.node_fqn())?);
    }
    for p in args.params_for(names.node_name()) {
        all.push((p.name.clone(), p.value.clone()));
    }
    let mut merged: Vec<(String, ParameterValue)> = Vec::new();
    for (name, value) in all {
        match merged.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = value,
            None => merged.push((name, value)),
        }
    }
    Ok(merged)
}

/// A node and its name resolver.
///
/// Drop order matters (`ros2-client` logs errors otherwise): drop the
/// entities first, then the `RosNode`, then the `Context`.
pub struct RosNode {
    node: Node,
    names: NameResolver,
}

impl RosNode {
    /// Creates the node named by `names` on `context`.
    pub fn new(
        context: &Context,
        names: NameResolver,
        options: NodeOptions,
    ) -> Result<RosNode, RosError> {
        let node_name = NodeName::new(names.namespace(), names.node_name()).map_err(|e| {
            crate::names::NameError {
                name: names.node_fqn(),
                reason: e.to_string(),
            }
        })?;
        let node = context
            .new_node(node_name, options)
            .map_err(|source| RosError::Node {
                name: names.node_fqn(),
                source,
            })?;
        Ok(RosNode { node, names })
    }

    /// The underlying `ros2-client` node.
    pub fn node(&self) -> &Node {
        &self.node
    }

    /// The underlying node, mutably (to create entities by hand).
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    /// The node's name resolver.
    pub fn names(&self) -> &NameResolver {
        &self.names
    }

    /// The spinner, which runs the parameter services and graph bookkeeping;
    /// spawn `spinner.spin()` on the executor.
    pub fn spinner(&mut self) -> Result<Spinner, RosError> {
        self.node.spinner().map_err(|source| RosError::Entity {
            what: format!("the spinner of {}", self.names.node_fqn()),
            source,
        })
    }

    /// The topic `name` (resolved: namespace, `~`, remaps) of type `T`, for
    /// a `kind` of endpoint (`publisher`, `subscription`: for errors).
    fn topic<T: RosType>(
        &mut self,
        kind: &str,
        name: &str,
        qos: &QosProfile,
    ) -> Result<(ros2_client::dds::rustdds::Topic, String), RosError> {
        let resolved = self.names.resolve_name(name)?;
        let what = format!("{kind} {resolved} [{}]", T::TYPE_NAME);
        match self
            .node
            .create_topic(&resolved, message_type_name::<T>()?, qos)
        {
            Ok(topic) => Ok((topic, what)),
            Err(source) => Err(RosError::Entity { what, source }),
        }
    }

    /// A publisher of `T` on `name` (resolved: namespace, `~`, remaps).
    pub fn publisher<T: RosType>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Publisher<T>, RosError> {
        self.publisher_as::<T, T>(name, qos)
    }

    /// A publisher on `name` of ROS type `T` whose messages are `M`, which
    /// must serialise exactly as `T` (e.g. a reused, shared `T` buffer).
    pub fn publisher_as<T: RosType, M: serde::Serialize>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Publisher<M>, RosError> {
        let (topic, what) = self.topic::<T>("publisher", name, qos)?;
        self.node
            .create_publisher(&topic, Some(qos.clone()))
            .map_err(|source| RosError::Entity { what, source })
    }

    /// A subscription to `T` on `name` (resolved like [`Self::publisher`]).
    pub fn subscription<T: RosType>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Subscription<T>, RosError> {
        let (topic, what) = self.topic::<T>("subscription", name, qos)?;
        self.node
            .create_subscription(&topic, Some(qos.clone()))
            .map_err(|source| RosError::Entity { what, source })
    }

    /// A server of `S` on `name`, with the Enhanced service mapping.
    pub fn server<S: RosService>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<ServiceServer<S>, RosError> {
        let resolved = self.names.resolve_name(name)?;
        let inner = self
            .node
            .create_server(
                SERVICE_MAPPING,
                &resolved,
                &service_type_name::<S>()?,
                qos.clone(),
                qos.clone(),
            )
            .map_err(|source| RosError::Entity {
                what: format!("service server {resolved} [{}]", S::TYPE_NAME),
                source,
            })?;
        Ok(ServiceServer {
            inner,
            name: resolved.to_string(),
        })
    }

    /// A client of `S` on `name`, with the Enhanced service mapping.
    pub fn client<S: RosService>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<ServiceClient<S>, RosError> {
        let resolved = self.names.resolve_name(name)?;
        let inner = self
            .node
            .create_client(
                SERVICE_MAPPING,
                &resolved,
                &service_type_name::<S>()?,
                qos.clone(),
                qos.clone(),
            )
            .map_err(|source| RosError::Entity {
                what: format!("service client {resolved} [{}]", S::TYPE_NAME),
                source,
            })?;
        Ok(ServiceClient {
            inner,
            name: resolved.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_msgs::std_types::{JointState, Trigger};

    #[test]
    fn type_names_map_to_ros2_client() {
        let t = message_type_name::<JointState>().unwrap();
        assert_eq!(t.dds_msg_type(), "sensor_msgs::msg::dds_::JointState_");
        let s = service_type_name::<Trigger>().unwrap();
        assert_eq!((s.package_name(), s.type_name()), ("std_srvs", "Trigger"));
    }

    // Published values: Jazzy's share/std_srvs/srv/Trigger.json and
    // share/sensor_msgs/msg/JointState.json (rmw_fastrtps announces the
    // _Request and _Response hashes on a service's endpoints).
    #[test]
    fn type_names_carry_the_rosidl_hashes() {
        assert_eq!(
            message_type_name::<JointState>().unwrap().type_hash(),
            Some("RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e")
        );
        let trigger = service_type_name::<Trigger>().unwrap();
        assert_eq!(
            trigger.request_type_hash(),
            Some("RIHS01_d010825374ce8918e72bfd826c82603e60f45419e932ea976f807b74a863a199")
        );
        assert_eq!(
            trigger.response_type_hash(),
            Some("RIHS01_2d946c21e2fc3f1e9ca6986a8191d85fcc70097a8bb7771a053564bc47009cdf")
        );
    }

    #[test]
    fn overrides_merge_files_then_command_line() {
        let dir = std::env::temp_dir().join(format!("ema_ros_params_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("p.yaml");
        std::fs::write(&file, "/**:\n  ros__parameters:\n    a: 1\n    b: x\n").unwrap();
        let argv = [
            "--ros-args",
            "--params-file",
            file.to_str().unwrap(),
            "-p",
            "a:=2",
            "-p",
            "other:c:=3",
        ];
        let (args, _) = RosArgs::parse(argv).unwrap();
        let names = NameResolver::new("n", "/", &args).unwrap();
        let got = parameter_overrides(&args, &names).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            got,
            vec![
                ("a".to_owned(), ParameterValue::Integer(2)),
                ("b".to_owned(), ParameterValue::String("x".into())),
            ]
        );
    }
}
