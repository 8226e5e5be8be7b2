"""porous-eos: tabulated compaction EOS of granular soils computed from the grain scale.

Pipeline (one module or package per stage, data flowing one way)::

    packing -> meshing -> fem/simulate -> fit -> table -> exporters
"""

__version__ = "0.1.0"
