mesh:
  preserve_volume: false
