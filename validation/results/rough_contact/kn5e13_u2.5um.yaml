contact:
  interface_stiffness: 5.0e13
  interface_closure: 2.5e-6
