"""The beam-assembly task (RAMP): model, geometry, location graph and ASP facts.

Public surface: ``load_beamset``, ``load_assembly`` (xml_io), ``Assembly`` (model),
``solve_geometry`` (geometry), ``build_location_graph`` (locations), ``BeamTask`` (task).
"""
