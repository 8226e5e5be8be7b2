contact:
  interface_stiffness: 2.0e14
  interface_closure: 1.0e-6
