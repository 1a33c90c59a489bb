"""Files and formats: what jaxgear reads from and writes to disk (layer 4, above the model,
the contact model and the analyses; below plotting, studies and the command line).

=======================  ===============================================================
module                   holds
=======================  ===============================================================
``paper_toml``           the paper's file form ([inertia], [gears], [mesh1], ...)
``graph_schema``         the graph file form's tables and keys, with units
``graph_toml``           reading the graph form to a GearTrain
``graph_writer``         writing a GearTrain in graph form
``toml_values``          TOML text of single values (both writers)
``config_files``         either form: read a file, the paper's train a graph is
``overrides``            ``--set NAME=VALUE`` and the names a drivetrain takes
``speeds``               the one parser of speed ranges (``--rpm``, spec files)
``files``                the one check of an output folder (``--out``)
``output``               writing results: CSV, NPZ, PNG bytes, all-or-nothing folders
=======================  ===============================================================

``jaxgear.config``, ``jaxgear.speeds`` and ``jaxgear.output`` re-export these names
under their old paths.
"""
