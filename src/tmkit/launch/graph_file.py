"""The graph file: a YAML description of the nodes to start, read into a
:class:`~tmkit.launch.graph.GraphSpec` with every error naming file, line and column.

A graph file::

    env: {RCUTILS_COLORIZED_OUTPUT: "1"}     # for every node (optional)
    shutdown: {sigint_timeout: 5, sigterm_timeout: 5}
    nodes:
      - name: scene                          # the ROS node name (required)
        package: tmkit_scene                 # found in AMENT_PREFIX_PATH (required)
        executable: scene_node               # <prefix>/lib/<package>/<exe> (required)
        namespace: /robot
        param_files: [../params/scene.yaml]  # relative to this file
        parameters: {publish_rate: 50.0}     # inline, may nest
        arguments: [--verbose]               # before --ros-args
        ros_arguments: [--log-level, debug]  # after the launcher's own --ros-args
        remappings: {joint_states: /robot/joint_states}
        env: {MUJOCO_GL: egl}
        ready:                               # when the node counts as up
          node: true                         # it is on the graph (default)
          services: [~/get_scene, {name: /reset, type: std_srvs/srv/Trigger}]
          actions: [/plan]
          topics: [/tf]
          timeout: 30
        restart: on-failure                  # or {policy, max_restarts, backoff, backoff_max}
        required: true                       # its death (restarts spent) stops the graph
        after: [sim]                         # default: the node before it in the file
"""

from __future__ import annotations

from pathlib import Path

import yaml

from tmkit.errors import location_in_text, one_of
from tmkit.launch.errors import LaunchError
from tmkit.launch.graph import (
    EndpointCheck,
    GraphSpec,
    NodeSpec,
    Readiness,
    RestartMode,
    RestartPolicy,
    ShutdownPolicy,
)
from tmkit.launch.names import (
    namespace_problem,
    node_name_problem,
    normalize_namespace,
    resolve_name,
    topic_name_problem,
)
from tmkit.launch.params import check_param_file, inline_parameters
from tmkit.launch.startup_order import check_start_order
from tmkit.launch.yaml_nodes import (
    YamlDocument,
    as_bool,
    as_int,
    as_list,
    as_scalar,
    as_seconds,
    as_str,
    as_str_list,
    fields,
    mapping_items,
    read_yaml,
)

GRAPH_KEYS = ("nodes", "env", "shutdown")
NODE_KEYS = (
    "name", "package", "executable", "namespace", "param_files", "parameters", "arguments",
    "ros_arguments", "remappings", "env", "ready", "restart", "required", "after",
)  # fmt: skip
READY_KEYS = ("node", "services", "actions", "topics", "timeout")
RESTART_KEYS = ("policy", "max_restarts", "backoff", "backoff_max")
SHUTDOWN_KEYS = ("sigint_timeout", "sigterm_timeout")
_TYPE_KIND = (("services", "srv"), ("actions", "action"), ("topics", "msg"))


def read_graph(path: Path) -> GraphSpec:
    """Read and validate the graph file at ``path`` (parameter files must exist)."""
    return parse_graph_document(read_yaml(path))


def parse_graph_document(doc: YamlDocument) -> GraphSpec:
    if doc.root is None:
        raise LaunchError(
            "the graph file is empty",
            location=location_in_text(doc.path, doc.text, 0),
            expected="a mapping with a 'nodes' list",
        )
    top = fields(doc, doc.root, "the graph file", GRAPH_KEYS, required=("nodes",))
    env = _env(doc, top["env"], "the graph's env") if "env" in top else ()
    shutdown = _shutdown(doc, top["shutdown"]) if "shutdown" in top else ShutdownPolicy()
    entries = as_list(doc, top["nodes"], "nodes")
    if not entries:
        raise doc.error(top["nodes"], "the graph has no nodes", expected="at least one node")
    base = doc.path.resolve().parent
    nodes: list[NodeSpec] = []
    after_nodes: dict[str, yaml.Node] = {}
    name_nodes: dict[str, yaml.Node] = {}
    for entry in entries:
        spec, after_node = _node(doc, entry, base, nodes[-1].name if nodes else None)
        if spec.name in name_nodes:
            first = doc.location(name_nodes[spec.name])
            raise doc.error(
                entry, f"node '{spec.name}' is defined twice (first at line {first.line})"
            )
        name_nodes[spec.name] = entry
        if after_node is not None:
            after_nodes[spec.name] = after_node
        nodes.append(spec)
    check_start_order(doc, nodes, after_nodes)
    return GraphSpec(path=doc.path, nodes=tuple(nodes), env=env, shutdown=shutdown)


def _node(
    doc: YamlDocument, entry: yaml.Node, base: Path, previous: str | None
) -> tuple[NodeSpec, yaml.Node | None]:
    f = fields(doc, entry, "a node", NODE_KEYS, required=("name", "package", "executable"))
    name = as_str(doc, f["name"], "'name'")
    problem = node_name_problem(name)
    if problem:
        raise doc.error(f["name"], f"invalid node name '{name}': {problem}")
    what = f"node '{name}'"
    namespace = "/"
    if "namespace" in f:
        namespace = normalize_namespace(as_str(doc, f["namespace"], "'namespace'", empty=True))
        problem = namespace_problem(namespace)
        if problem:
            raise doc.error(f["namespace"], f"invalid namespace '{namespace}': {problem}")
    param_files: list[Path] = []
    listed = as_str_list(doc, f["param_files"], "'param_files'") if "param_files" in f else []
    for text, item in listed:
        path = (base / Path(text).expanduser()).resolve()
        check_param_file(doc, item, path)
        param_files.append(path)
    after: tuple[str, ...] = (previous,) if previous else ()
    if "after" in f:
        after = tuple(dict.fromkeys(n for n, _ in as_str_list(doc, f["after"], "'after'")))
    spec = NodeSpec(
        name=name,
        package=as_str(doc, f["package"], "'package'"),
        executable=as_str(doc, f["executable"], "'executable'"),
        namespace=namespace,
        param_files=tuple(param_files),
        parameters=inline_parameters(doc, f["parameters"]) if "parameters" in f else (),
        arguments=_strings(doc, f, "arguments"),
        ros_arguments=_strings(doc, f, "ros_arguments"),
        remappings=_remappings(doc, f["remappings"]) if "remappings" in f else (),
        env=_env(doc, f["env"], f"the env of {what}") if "env" in f else (),
        ready=_readiness(doc, f["ready"], name, namespace) if "ready" in f else Readiness(),
        restart=_restart(doc, f["restart"]) if "restart" in f else RestartPolicy(),
        required=as_bool(doc, f["required"], "'required'") if "required" in f else True,
        after=after,
        at=doc.location(entry),
        package_at=doc.location(f["package"]),
        executable_at=doc.location(f["executable"]),
    )
    return spec, f.get("after")


def _strings(doc: YamlDocument, f: dict[str, yaml.Node], key: str) -> tuple[str, ...]:
    if key not in f:
        return ()
    return tuple(
        str(as_scalar(doc, item, f"an entry of '{key}'")) for item in as_list(doc, f[key], key)
    )


def _env(doc: YamlDocument, node: yaml.Node, what: str) -> tuple[tuple[str, str], ...]:
    env: list[tuple[str, str]] = []
    for key, key_node, value_node in mapping_items(doc, node, what):
        if not key.replace("_", "a").isalnum() or key[0].isdigit() or not key.isascii():
            raise doc.error(key_node, f"'{key}' is not a valid environment variable name")
        value = as_scalar(doc, value_node, f"the value of {key}")
        if isinstance(value, bool):
            raise doc.error(value_node, f"the value of {key} is a boolean: quote it ('true')")
        env.append((key, str(value)))
    return tuple(env)


def _remappings(doc: YamlDocument, node: yaml.Node) -> tuple[tuple[str, str], ...]:
    found: list[tuple[str, str]] = []
    for key, key_node, value_node in mapping_items(doc, node, "'remappings'"):
        target = as_str(doc, value_node, f"the remapping of '{key}'")
        for text, at in ((key, key_node), (target, value_node)):
            problem = topic_name_problem(text)
            if problem:
                raise doc.error(at, f"invalid name '{text}' in 'remappings': {problem}")
        found.append((key, target))
    return tuple(found)


def _readiness(doc: YamlDocument, node: yaml.Node, name: str, namespace: str) -> Readiness:
    f = fields(doc, node, f"the 'ready' of node '{name}'", READY_KEYS)
    checks: dict[str, tuple[EndpointCheck, ...]] = {}
    for key, kind in _TYPE_KIND:
        items = as_list(doc, f[key], f"'{key}'") if key in f else []
        checks[key] = tuple(_endpoint(doc, item, key, kind, name, namespace) for item in items)
    return Readiness(
        node=as_bool(doc, f["node"], "'node'") if "node" in f else True,
        services=checks["services"],
        actions=checks["actions"],
        topics=checks["topics"],
        timeout=as_seconds(doc, f["timeout"], "'timeout'") if "timeout" in f else 30.0,
    )


def _endpoint(
    doc: YamlDocument, item: yaml.Node, key: str, kind: str, node: str, namespace: str
) -> EndpointCheck:
    type_name: str | None = None
    if isinstance(item, yaml.MappingNode):
        f = fields(doc, item, f"an entry of '{key}'", ("name", "type"), required=("name",))
        name_node = f["name"]
        if "type" in f:
            type_name = as_str(doc, f["type"], "'type'")
            parts = type_name.split("/")
            if len(parts) != 3 or parts[1] != kind or not all(parts):
                raise doc.error(
                    f["type"], f"'{type_name}' is not a {key[:-1]} type", f"'package/{kind}/Name'"
                )
    else:
        name_node = item
    text = as_str(doc, name_node, f"an entry of '{key}'")
    problem = topic_name_problem(text)
    if problem:
        raise doc.error(name_node, f"invalid name '{text}' in '{key}': {problem}")
    return EndpointCheck(name=resolve_name(text, namespace, node), type=type_name)


def _restart(doc: YamlDocument, node: yaml.Node) -> RestartPolicy:
    modes = [m.value for m in RestartMode]
    f: dict[str, yaml.Node]
    if isinstance(node, yaml.ScalarNode):
        f = {"policy": node}
    else:
        f = fields(doc, node, "'restart'", RESTART_KEYS, required=("policy",))
    text = as_str(doc, f["policy"], "the restart policy")
    if text not in modes:
        raise doc.error(f["policy"], f"unknown restart policy '{text}'", expected=one_of(modes))
    default = RestartPolicy()
    policy = RestartPolicy(
        mode=RestartMode(text),
        max_restarts=as_int(doc, f["max_restarts"], "'max_restarts'")
        if "max_restarts" in f
        else default.max_restarts,
        backoff=as_seconds(doc, f["backoff"], "'backoff'", positive=False)
        if "backoff" in f
        else default.backoff,
        backoff_max=as_seconds(doc, f["backoff_max"], "'backoff_max'", positive=False)
        if "backoff_max" in f
        else default.backoff_max,
    )
    if policy.backoff_max < policy.backoff:
        raise doc.error(node, "'backoff_max' is less than 'backoff'")
    return policy


def _shutdown(doc: YamlDocument, node: yaml.Node) -> ShutdownPolicy:
    f = fields(doc, node, "'shutdown'", SHUTDOWN_KEYS)
    default = ShutdownPolicy()
    return ShutdownPolicy(
        sigint_timeout=as_seconds(doc, f["sigint_timeout"], "'sigint_timeout'")
        if "sigint_timeout" in f
        else default.sigint_timeout,
        sigterm_timeout=as_seconds(doc, f["sigterm_timeout"], "'sigterm_timeout'")
        if "sigterm_timeout" in f
        else default.sigterm_timeout,
    )
