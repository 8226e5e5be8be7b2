contact:
  penalty_scale: 0.1
