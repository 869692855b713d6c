"""The plant: payload, elastic cables, quadrotors and rotors (``docs/MODEL.md`` §2-§4)."""
