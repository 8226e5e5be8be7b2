contact:
  interface_stiffness: 2.0e14
  interface_closure: 2.0e-6
