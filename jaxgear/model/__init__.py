"""The model layer: parameters, the drivetrain graph, excitations, force laws, the vector field, presets.

Modules, lower ones first (a module imports only from those above it in this list, and
from ``jaxgear._errors`` / ``jaxgear._runtime``):

* ``ranges``: the validity ranges of the parameters; ``leaves``: numbers as array leaves;
  ``rational``: the GCD of rational orders;
* ``mesh_excitation``: :class:`MeshExcitation`; ``motor``: :class:`Motor`, ripple maps and
  the load check; ``drivetrain``: the paper's :class:`Drivetrain`; ``validation``:
  :func:`validate`; ``params``: re-exports these (the module that held them);
* ``parts``: :class:`Body`, :class:`Shaft`, :class:`Mesh`; ``structure``: the kinematic
  analysis of a train; ``linear_form``: the matrices of the equations of motion;
  ``graph``: :class:`GearTrain`, :func:`paper_graph`, :func:`as_train`;
* ``excitation``: the excitations in time; ``forcelaw``: the backlash force laws;
  ``equations``: the vector field; ``mechanics``: the linearised matrices; ``paths``:
  dotted parameter names; ``planetary``: planetary stages; ``presets``: the paper's
  trains.
"""
