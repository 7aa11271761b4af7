# The layers under src/, each a library that links only the layers below it (docs/architecture.md):
# engine -> io -> run (with probes/) -> cli; log, the logging room, beside the engine.
add_subdirectory(log)
add_subdirectory(engine)
add_subdirectory(io)
add_subdirectory(run)
add_subdirectory(cli)
