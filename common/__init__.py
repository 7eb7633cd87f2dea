"""What every package needs: configuration dataclass loading, atomic writes, angle and argument helpers.

Imports only the standard library, numpy and pyyaml; every other package (envs, traversability,
planning, scripts) may import it, and it imports none of them.
"""
