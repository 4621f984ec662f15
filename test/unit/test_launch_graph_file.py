"""Graph files: what a valid one means, and that every bad one gets one LaunchError naming
file, line and column and what was expected (never another exception)."""

from __future__ import annotations

import gc
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tmkit.launch import LaunchError, RestartMode, read_graph
from tmkit.launch.graph_file import NODE_KEYS

FULL = """\
env: {GRAPH_WIDE: "1"}
shutdown: {sigint_timeout: 2, sigterm_timeout: 1.5}
nodes:
  - name: sim
    package: tmkit_sim
    executable: sim_node
  - name: scene
    package: tmkit_scene
    executable: scene_node
    namespace: robot
    param_files: [params/scene.yaml]
    parameters: {rate: 50.0, frames: [a, b], limits: {velocity: 1.5, enabled: true}}
    arguments: [--verbose, 3]
    ros_arguments: [--log-level, debug]
    remappings: {joint_states: /robot/joint_states}
    env: {MUJOCO_GL: egl, ROS_LOG_DIR: /tmp/x}
    ready:
      node: true
      services: [~/get_scene, {name: reset, type: std_srvs/srv/Trigger}]
      actions: [/plan]
      topics: [/tf]
      timeout: 12
    restart: {policy: on-failure, max_restarts: 5, backoff: 0.5, backoff_max: 4}
    required: false
    after: [sim]
  - name: recorder
    package: tmkit_bag
    executable: recorder
    restart: always
    after: []
"""

PARAMS = "scene:\n  ros__parameters:\n    rate: 10\n"


def write(tmp_path: Path, text: str, name: str = "graph.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def graph_with(tmp_path: Path, node_body: str, extra: str = "") -> Path:
    """A one-node graph file whose node entry has ``node_body`` after its three keys."""
    text = f"{extra}nodes:\n  - name: n\n    package: p\n    executable: e\n{node_body}"
    return write(tmp_path, text)


def error_of(path: Path) -> LaunchError:
    with pytest.raises(LaunchError) as caught:
        read_graph(path)
    return caught.value


@pytest.fixture
def full_graph(tmp_path: Path) -> Path:
    (tmp_path / "params").mkdir()
    (tmp_path / "params" / "scene.yaml").write_text(PARAMS)
    return write(tmp_path, FULL)


def test_a_full_graph_reads_into_its_values(full_graph: Path) -> None:
    graph = read_graph(full_graph)
    assert [n.name for n in graph.nodes] == ["sim", "scene", "recorder"]
    assert graph.env == (("GRAPH_WIDE", "1"),)
    assert (graph.shutdown.sigint_timeout, graph.shutdown.sigterm_timeout) == (2.0, 1.5)
    scene = graph.node("scene")
    assert scene.namespace == "/robot" and scene.full_name == "/robot/scene"
    assert scene.param_files == ((full_graph.parent / "params" / "scene.yaml").resolve(),)
    assert dict(scene.parameters) == {
        "rate": 50.0,
        "frames": ("a", "b"),
        "limits.velocity": 1.5,
        "limits.enabled": True,
    }
    assert scene.arguments == ("--verbose", "3")
    assert scene.ros_arguments == ("--log-level", "debug")
    assert scene.remappings == (("joint_states", "/robot/joint_states"),)
    assert dict(scene.env) == {"MUJOCO_GL": "egl", "ROS_LOG_DIR": "/tmp/x"}
    ready = scene.ready
    assert [(c.name, c.type) for c in ready.services] == [
        ("/robot/scene/get_scene", None),
        ("/robot/reset", "std_srvs/srv/Trigger"),
    ]
    assert [c.name for c in ready.actions] == ["/plan"]
    assert [c.name for c in ready.topics] == ["/tf"]
    assert ready.timeout == 12.0
    policy = scene.restart
    assert (policy.mode, policy.max_restarts, policy.backoff, policy.backoff_max) == (
        RestartMode.ON_FAILURE,
        5,
        0.5,
        4.0,
    )
    assert scene.required is False
    assert scene.after == ("sim",)


def test_defaults_start_each_node_after_the_one_before(full_graph: Path) -> None:
    graph = read_graph(full_graph)
    sim, recorder = graph.node("sim"), graph.node("recorder")
    assert sim.after == () and recorder.after == ()  # `after: []` starts it at once
    assert sim.required and sim.restart.mode is RestartMode.NEVER and sim.ready.node
    assert recorder.restart.mode is RestartMode.ALWAYS
    text = "nodes:\n" + "".join(
        f"  - {{name: n{i}, package: p, executable: e}}\n" for i in range(4)
    )
    chain = read_graph(write(full_graph.parent, text, "chain.yaml"))
    assert [n.after for n in chain.nodes] == [(), ("n0",), ("n1",), ("n2",)]


def test_unknown_key_names_line_column_and_the_valid_keys(tmp_path: Path) -> None:
    error = error_of(graph_with(tmp_path, "    restart_policy: never\n"))
    assert error.location is not None
    assert (error.location.line, error.location.column) == (5, 5)
    assert "unknown key 'restart_policy' in a node" in error.message
    assert error.expected is not None
    for key in ("restart", "required", "ready", "after"):
        assert key in error.expected
    assert str(error).startswith(f"{tmp_path / 'graph.yaml'}:5:5: ")
    assert "^" * len("restart_policy") in str(error)


@pytest.mark.parametrize(
    ("body", "line", "fragment"),
    [
        ("    required: maybe\n", 5, "'required' must be true or false, not a string"),
        ("    namespace: [a]\n", 5, "'namespace' must be a string, not a list"),
        ("    ready: {timeout: -1}\n", 5, "'timeout' must be > 0"),
        ("    ready: {timeout: .nan}\n", 5, "'timeout' must be > 0"),
        ("    ready: {timeout: 1e400}\n", 5, "'timeout' must be > 0"),
        ("    ready: {timeout: 1.0e400}\n", 5, "'timeout' must be > 0"),
        ("    ready: {timeout: soon}\n", 5, "'timeout' must be a number, not a string"),
        ("    ready: {services: [1]}\n", 5, "an entry of 'services' must be a string"),
        ("    ready: {services: ['bad name']}\n", 5, "invalid name 'bad name'"),
        ("    ready: {actions: [{name: /a, type: pkg/srv/A}]}\n", 5, "is not a action type"),
        ("    restart: sometimes\n", 5, "unknown restart policy 'sometimes'"),
        ("    restart: {max_restarts: 2}\n", 5, "'restart' has no 'policy'"),
        ("    restart: {policy: always, max_restarts: -1}\n", 5, "'max_restarts' must be"),
        ("    restart: {policy: always, max_restarts: 1" + "0" * 5000 + "}\n", 5, "cannot read"),
        ("    restart: {policy: always, backoff: 5, backoff_max: 1}\n", 5, "'backoff_max' is"),
        ("    parameters: {a: [1, x]}\n", 5, "parameter 'a' mixes int, str"),
        ("    parameters: {a: []}\n", 5, "parameter 'a' is an empty list"),
        ("    parameters: {a: .inf}\n", 5, "must be a finite number"),
        ("    parameters: {a: null}\n", 5, "parameter 'a' must be a string"),
        ("    parameters: {'bad key': 1}\n", 5, "'bad key' is not a valid parameter name"),
        ("    env: {1X: a}\n", 5, "'1X' is not a valid environment variable name"),
        ("    env: {X: true}\n", 5, "is a boolean"),
        ('    env: {X: "a\\0b"}\n', 5, "contains a NUL character"),
        ("    remappings: {a: 'b c'}\n", 5, "invalid name 'b c' in 'remappings'"),
        ("    after: n\n", 5, "'after' must be a list"),
        ("    after: [n]\n", 5, "node 'n' cannot start after itself"),
        ("    after: [ghost]\n", 5, "'after' names an unknown node 'ghost'"),
        ("    param_files: [missing.yaml]\n", 5, "parameter file not found"),
        ("    name: again\n", 5, "'name' given twice in a node"),
    ],
)
def test_bad_fields_point_at_themselves(
    tmp_path: Path, body: str, line: int, fragment: str
) -> None:
    error = error_of(graph_with(tmp_path, body))
    assert fragment in error.message
    assert error.location is not None and error.location.line == line
    assert error.location.file == str(tmp_path / "graph.yaml")


def test_missing_fields_name_the_entry_and_the_field(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "nodes:\n  - name: a\n    package: p\n"))
    assert error.message == "a node has no 'executable'"
    assert error.location is not None and (error.location.line, error.location.column) == (2, 5)
    error = error_of(write(tmp_path, "env: {}\n"))
    assert error.message == "the graph file has no 'nodes'"
    error = error_of(write(tmp_path, "nodes: []\n"))
    assert "no nodes" in error.message


def test_node_names_are_unique_and_valid(tmp_path: Path) -> None:
    entry = "  - {name: a, package: p, executable: e}\n"
    twice = "nodes:\n" + entry + entry
    error = error_of(write(tmp_path, twice))
    assert "defined twice (first at line 2)" in error.message
    assert error.location is not None and error.location.line == 3
    error = error_of(write(tmp_path, "nodes:\n  - {name: 9lives, package: p, executable: e}\n"))
    assert "invalid node name '9lives'" in error.message
    error = error_of(write(tmp_path, "nodes:\n  - {name: 'true', package: p, executable: 1}\n"))
    assert "'executable' must be a string, not an integer" in error.message


def test_a_start_order_cycle_is_reported_with_its_path(tmp_path: Path) -> None:
    text = (
        "nodes:\n"
        "  - {name: a, package: p, executable: e, after: [c]}\n"
        "  - {name: b, package: p, executable: e}\n"
        "  - {name: c, package: p, executable: e}\n"
    )
    error = error_of(write(tmp_path, text))
    assert "cycle" in error.message
    assert all(n in error.message for n in "abc")
    assert error.location is not None and error.location.line == 2


def test_parameter_file_errors_name_the_parameter_file(tmp_path: Path) -> None:
    (tmp_path / "p.yaml").write_text("scene:\n  ros__parameters: {rate: [1, 2}\n")
    error = error_of(graph_with(tmp_path, "    param_files: [p.yaml]\n"))
    assert error.location is not None and error.location.file == str(tmp_path / "p.yaml")
    assert error.location.line == 2
    (tmp_path / "q.yaml").write_text("- just a list\n")
    error = error_of(graph_with(tmp_path, "    param_files: [q.yaml]\n"))
    assert "must be a mapping" in error.message and error.expected is not None
    (tmp_path / "dir.yaml").mkdir()
    error = error_of(graph_with(tmp_path, "    param_files: [dir.yaml]\n"))
    assert "is not a file" in error.message
    error = error_of(graph_with(tmp_path, f"    param_files: [{'p' * 300}.yaml]\n"))
    assert "parameter file cannot be opened: File name too long" in error.message
    assert error.location is not None and error.location.line == 5


def test_lines_are_counted_as_editors_count_them(tmp_path: Path) -> None:
    """YAML also breaks lines at "\r", NEL and U+2028; the errors count "\n" only, as
    every other format's errors and the editors do."""
    for odd in ("\r", "\u2028", "\x85"):
        text = f"# one{odd}# two\nnodes: []\nbogus: 1\n"
        path = tmp_path / "graph.yaml"
        path.write_bytes(text.encode())
        error = error_of(path)
        assert "bogus" in error.message
        assert error.location is not None
        assert (error.location.line, error.location.column) == (3, 1)


def test_a_file_too_long_for_a_config_is_refused(tmp_path: Path) -> None:
    from tmkit.launch.yaml_nodes import MAX_YAML_CHARS

    error = error_of(write(tmp_path, "nodes: []\n# " + "x" * MAX_YAML_CHARS + "\n"))
    assert f"longer than {MAX_YAML_CHARS} characters" in error.message
    assert error.location is not None and error.location.line == 2


def test_unreadable_files_get_one_clear_message(tmp_path: Path) -> None:
    error = error_of(tmp_path / "absent.yaml")
    assert str(error) == f"{tmp_path / 'absent.yaml'}: no such file"
    path = tmp_path / "bytes.yaml"
    path.write_bytes(b"nodes:\n  - name: \xff\xfe\n")
    error = error_of(path)
    assert "not valid UTF-8" in error.message
    assert error.location is not None and (error.location.line, error.location.column) == (2, 11)
    error = error_of(write(tmp_path, ""))
    assert "empty" in error.message
    error = error_of(write(tmp_path, "nodes: [\n"))
    assert error.message.startswith("malformed YAML")
    assert error.location is not None
    error = error_of(write(tmp_path, "a: 1\n---\nb: 2\n"))
    assert "single document" in error.message
    error = error_of(write(tmp_path, "nodes: \x07\n"))
    assert "not allowed" in error.message


def test_deep_nesting_is_refused_quickly(tmp_path: Path) -> None:
    deep = "nodes: " + "[" * 50_000 + "]" * 50_000 + "\n"
    start = time.process_time()
    error = error_of(write(tmp_path, deep))
    assert "nested more than 64 levels deep" in error.message
    assert error.location is not None and error.location.line == 1  # (fuzzing: it had none)
    assert time.process_time() - start < 2.0
    nested = "{a: " * 40 + "1" + "}" * 40
    error = error_of(graph_with(tmp_path, f"    parameters: {nested}\n"))
    assert "nested more than" in error.message


def test_aliases_are_shared_not_expanded(tmp_path: Path) -> None:
    """A billion-laughs file stays cheap: aliased nodes are not copied."""
    laughs = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    laughs += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    text = "\n".join(laughs) + "\nnodes: *a8\n"
    start = time.process_time()
    error = error_of(write(tmp_path, text))
    assert "unknown key 'a0'" in error.message
    assert time.process_time() - start < 1.0


VALID_SMALL = (
    "env: {A: b}\nnodes:\n  - name: scene\n    package: p\n    executable: e\n"
    "    parameters: {x: 1, y: [1.0, 2.0], s: {t: 'u'}}\n"
    "    ready: {services: [~/get], timeout: 3}\n"
    "    restart: {policy: on-failure, max_restarts: 2}\n"
    "  - {name: b, package: p, executable: e, after: [scene], required: false}\n"
)


MUTATIONS = st.sampled_from(
    ["", ":", "[", "{", "-", " ", "\n", "'", "*", "&a", "!!python/object:os.system", "\t",
     "\xff", "1e999", ".nan", "9" * 30, "~", "null", "<<: *a", "%YAML 1.1\n", "\x00"]
)  # fmt: skip
POSITIONS = st.integers(min_value=0, max_value=len(VALID_SMALL))


def check_mutation(directory: Path, position: int, cut: int, insert: str) -> None:
    """The mutated file either reads or fails with a LaunchError, within 1 s of CPU
    (CPU time, not wall time: the machines are shared). The collector is off while the
    file is read: its passes over this process's heap (hypothesis's state after 10^5
    examples, every test module loaded) are not the reader's time; it runs again, on
    its usual thresholds, once the reading is over (as in test/fuzz/harness.py)."""
    text = VALID_SMALL[:position] + insert + VALID_SMALL[position + cut :]
    path = directory / "fuzz.yaml"
    # "\xff" stands for the byte 0xff (not valid UTF-8), not the character U+00FF.
    path.write_bytes(text.encode("utf-8").replace(b"\xc3\xbf", b"\xff"))
    gc.disable()
    start = time.process_time()
    try:
        read_graph(path)
    except LaunchError as error:
        assert error.location is None or error.location.file == str(path)
        assert str(error)
    finally:
        seconds = time.process_time() - start
        gc.enable()
    assert seconds < 1.0, f"{seconds:.2f} s of CPU time"


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(position=POSITIONS, cut=st.integers(0, 12), insert=MUTATIONS)
def test_mutated_graph_files_fail_only_with_launch_errors(
    tmp_path: Path, position: int, cut: int, insert: str
) -> None:
    check_mutation(tmp_path, position, cut, insert)


@pytest.mark.slow
@settings(max_examples=100_000, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    position=POSITIONS,
    cut=st.integers(0, 40),
    insert=MUTATIONS
    | st.text(max_size=40)
    | st.binary(max_size=20).map(lambda b: b.decode("latin-1")),
)
def test_many_mutated_graph_files_fail_only_with_launch_errors(
    tmp_path: Path, position: int, cut: int, insert: str
) -> None:
    """The long run (issue 8): 10^5 mutations, text and bytes included."""
    check_mutation(tmp_path, position, cut, insert)


def test_every_node_key_is_documented_in_the_module_docstring() -> None:
    import tmkit.launch.graph_file as module

    assert module.__doc__ is not None
    for key in NODE_KEYS:
        assert f"{key}:" in module.__doc__


# Regressions found by fuzzing (test/fuzz/test_fuzz_launch.py).
def test_aliases_cannot_multiply_inline_parameters(tmp_path: Path) -> None:
    """A fan of aliased mappings names 9^8 parameters in 300 bytes: it took minutes."""
    fan = ["p0: &p0 {" + ", ".join(f"k{j}: 1" for j in range(9)) + "}"]
    fan += [f"p{i}: &p{i} {{" + ", ".join(f"k{j}: *p{i - 1}" for j in range(9)) + "}"
            for i in range(1, 9)]  # fmt: skip
    path = graph_with(tmp_path, "    parameters:\n" + "".join(f"      {p}\n" for p in fan))
    start = time.process_time()
    with pytest.raises(LaunchError, match="more than 10000 inline parameters") as info:
        read_graph(path)
    assert time.process_time() - start < 1.0
    assert info.value.location is not None


def test_an_empty_graph_file_is_located(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "# nothing here\n"))
    assert "empty" in error.message and error.location is not None
