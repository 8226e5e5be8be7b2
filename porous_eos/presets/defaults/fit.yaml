# Defaults of the 'fit' section (SI units). Every key of config.py's FitConfig has its default here.
fit: {}
