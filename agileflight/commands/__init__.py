"""Command groups of the `agileflight` CLI; each module has `register(subparsers)`."""
