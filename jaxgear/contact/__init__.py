"""Tooth contact: the quasi-static loaded tooth contact model (LTCA) and TE/stiffness import.

:mod:`jaxgear.contact.ltca` is the front door (every name of the model, and its
description); the parts, one concept a module: ``geometry``, ``modifications``,
``compliance``, ``hertz``, ``face``, ``solve``, ``series``, ``calibration``, ``trains``,
``iso6336``, ``load_distribution``, ``tooth_tables`` and ``te_import``.
"""
