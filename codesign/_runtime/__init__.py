"""Runtime concerns of the processes codesign runs in (private).

One home for what is about the process rather than the physics: stop requests
(:mod:`~codesign._runtime.interrupt`) and the signal handlers that make them
(:mod:`~codesign._runtime.signals`), the allocator's tuning
(:mod:`~codesign._runtime.malloc`), the self-test work units of the executors
(:mod:`~codesign._runtime.selftest`) and the capture of what solvers print
(:mod:`~codesign._runtime.capture`). Nothing is imported here: each module is
imported where it is used (the command line's start-up stays short).

Import convention::

    from codesign._runtime import interrupt as _interrupt
    from codesign._runtime.capture import captured
"""
