contact:
  interface_stiffness: 1.0e14
  interface_closure: 2.0e-6
