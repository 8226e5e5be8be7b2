# Defaults of the 'fem' section (SI units). Every key of config.py's FemConfig has its default here.
fem: {}
