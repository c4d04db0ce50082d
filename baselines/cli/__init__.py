"""The ``sc-baselines`` command: ``main`` is the dispatcher (the exit-code contract), each
other module one command group declaring its ``COMMANDS`` (``command.Command``); ``outcome``
is how a command that computes one record ends."""
