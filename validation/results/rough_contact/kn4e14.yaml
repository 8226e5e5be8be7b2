contact:
  interface_stiffness: 4.0e14
