"""Sub-commands of ``fuzzy-skills``: one module per area, each with ``register(subparsers)``."""
