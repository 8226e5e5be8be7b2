contact:
  interface_stiffness: 2.0e14
