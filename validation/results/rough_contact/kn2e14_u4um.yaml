contact:
  interface_stiffness: 2.0e14
  interface_closure: 4.0e-6
