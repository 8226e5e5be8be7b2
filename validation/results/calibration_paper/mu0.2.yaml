contact:
  friction: 0.2
