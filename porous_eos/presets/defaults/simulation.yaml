# Defaults of the 'simulation' section (SI units). Every key of config.py's SimulationConfig has its default here.
simulation: {}
