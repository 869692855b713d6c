"""The plant: payload, elastic cables, quadrotors and rotors (``equations.md`` §2-§4)."""
