"""Data flows one way (issue 26): the paper's Drivetrain becomes its GearTrain once, at the
entrance of each analysis, and a linear form built once is handed down to what needs it.

The decision behind it: a design parameter named on the Drivetrain (``I1``, ``ripple``,
``crown``, ...) is set on the converted graph, where the same short name resolves
(:mod:`jaxgear.model.paths`), instead of converting again inside each traced program. That
is only right if setting a name on the graph is the same as setting it on the Drivetrain and
converting: checked here leaf by leaf for every name (it was not, for ``crown``: the graph's
meshes were replaced by bare excitations).
"""

from __future__ import annotations

import jax
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis import derivatives
from jaxgear.analysis import sensitivity as sens
from jaxgear.analysis.design import PARAMETERS, get_param, set_param
from jaxgear.examples import example_train
from jaxgear.model import graph, linear_form


@pytest.fixture
def conversions(monkeypatch):
    """The list of Drivetrains converted to graphs (paper_graph calls) while a test runs."""
    calls = []
    real = graph.paper_graph
    monkeypatch.setattr(graph, "paper_graph", lambda s: calls.append(s) or real(s))
    return calls


@pytest.fixture
def builds(monkeypatch):
    """The number of linear forms built while a test runs (every module that imported it)."""
    import sys
    count = [0]
    real = linear_form.linear_form

    def counted(train, grounded):
        count[0] += 1
        return real(train, grounded)

    for name, mod in list(sys.modules.items()):
        if name.startswith("jaxgear") and getattr(mod, "linear_form", None) is real:
            monkeypatch.setattr(mod, "linear_form", counted)
    return count


def _leaves_equal(a, b) -> bool:
    if jax.tree_util.tree_structure(a) != jax.tree_util.tree_structure(b):
        return False
    return all(np.array_equal(np.asarray(x, float), np.asarray(y, float), equal_nan=True)
               for x, y in zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))


def _moved(system, name):
    if name == "crown":
        return 0.7
    if name == "ripple_phase":
        return 0.3
    v = float(np.asarray(get_param(system, name)))
    return 1.1 * v if v else 0.05


@pytest.mark.parametrize("train,damping", [("A", "steady"), ("B", "transient")])
def test_a_name_set_on_the_graph_is_the_name_set_on_the_drivetrain(train, damping):
    """For every named parameter: set on the Drivetrain then converted equals converted
    then set on the graph, leaf by leaf and exactly (the same arithmetic in both routes)."""
    s = jg.paper_train(train, 200.0, damping=damping)
    g = jg.paper_graph(s)
    for name in PARAMETERS:
        v = _moved(s, name)
        assert _leaves_equal(jg.paper_graph(set_param(s, name, v)), set_param(g, name, v)), name
        assert float(get_param(set_param(g, name, v), name)) == pytest.approx(v, rel=1e-12), name


def test_crown_on_a_graph_is_the_paper_meshes_only():
    g = jg.paper_graph(jg.paper_train("B", 200.0))
    assert float(get_param(g, "crown")) == 1.0
    planetary = example_train("planetary")
    with pytest.raises(jg.ParameterError, match="crown.*m1, m2"):
        set_param(planetary, "crown", 1.0)


def test_a_periodic_problem_converts_once_and_holds_the_train(conversions):
    s = jg.paper_train("A", 200.0)
    model = jg.make_model("nti", "exact")
    conversions.clear()
    problem = jg.shooting(s, model, parameter="ripple", rpm=6500.0)
    assert len(conversions) == 1 and isinstance(problem.system, jg.GearTrain)
    train, w1, _ = problem.at(0.2)
    assert len(conversions) == 1                       # the parameter is set on the graph
    assert _leaves_equal(train, jg.paper_graph(set_param(s, "ripple", 0.2)))
    assert w1 == pytest.approx(6500.0 * np.pi / 30.0)
    # the Drivetrain's names are still checked as the Drivetrain's (same message as before)
    with pytest.raises(jg.ParameterError, match="I7"):
        jg.shooting(s, model, parameter="I7", rpm=6500.0)


def test_an_objective_and_its_gradient_each_convert_once(conversions, monkeypatch):
    s = jg.paper_train("A", 200.0)
    conversions.clear()
    obj = sens.make_objective("rms", s, rpm=[6500.0], branch="equilibrium")
    assert len(conversions) == 1
    seen = []

    def fake(objective, system, p0, design):        # the compiled gradient, not run here
        seen.append(system)
        return 1.0, {n: 0.0 for n in p0}

    monkeypatch.setattr(derivatives, "_value_and_grad_reverse", fake)
    sens.value_and_gradient(obj, s, ["I1", "crown"], strict=False)
    assert len(conversions) == 2 and isinstance(seen[0], jg.GearTrain)
    # a dotted name is still refused on the Drivetrain, before any conversion
    with pytest.raises(jg.ParameterError, match="dotted name"):
        sens.value_and_gradient(obj, s, ["body.g1.inertia"], strict=False)


def test_the_static_state_and_the_modes_build_the_form_once(builds):
    s = jg.paper_graph(jg.paper_train("A", 200.0))
    model = jg.make_model("nti")
    builds[0] = 0
    jg.static_equilibrium(model, s)
    assert builds[0] == 1                      # it used to build it again for the static forces
    from jaxgear.model.equations import static_coordinates
    static_coordinates(model, s)
    assert builds[0] == 2
    with jax.disable_jit():                    # the body of the compiled modal program
        m = jg.modes(s)
    assert builds[0] == 3                      # five before: A, K, C and the shapes each built it
    np.testing.assert_allclose(m.frequencies_hz, jg.modes(jg.paper_train("A", 200.0)).frequencies_hz,
                               rtol=1e-12)


def test_simulate_hands_its_form_to_the_compiled_program(builds, monkeypatch):
    from jaxgear.analysis import simulate as sim
    from jaxgear.model.equations import Prepared

    seen, real = [], sim._solve
    monkeypatch.setattr(sim, "_solve", lambda model, system, *a: seen.append(system) or real(model, system, *a))
    s = jg.paper_graph(jg.paper_train("A", 200.0))
    builds[0] = 0
    h = jg.simulate(s, jg.make_model("nti"), 6000.0, 2e-3)
    assert seen and all(isinstance(p, Prepared) for p in seen)
    # the form, and the record's static mesh forces (GearTrain.mean_mesh_forces); none in the program
    assert builds[0] == 2 and np.all(np.isfinite(h.q))
