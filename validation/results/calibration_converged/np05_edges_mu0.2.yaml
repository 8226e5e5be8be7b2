contact:
  friction: 0.2
  edge_to_edge: true
fem:
  element: tet4_nodal_pressure
  nodal_pressure_stabilization: 0.05
