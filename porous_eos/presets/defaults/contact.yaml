# Defaults of the 'contact' section (SI units). Every key of config.py's ContactConfig has its default here.
contact: {}
