"""The examples, installed as ``railmdo.examples``: ``python -m railmdo.examples.sellar OUT``
runs the Sellar MDO example from any folder; ``railmdo init --examples`` copies the example
inputs (``my_vehicle.toml``, ``my_psd.csv``) into the current folder. The third-party backend
example ``backend_plugin/`` is a distribution of its own (``pip install examples/backend_plugin``
from a clone)."""
