"""One module per ``fourtle`` command: ``HELP``, ``add_arguments(parser)``, ``run(args) -> int``.

Modules import heavy things (Qt, meshio) inside ``run`` so that ``fourtle --help`` stays fast.
"""
