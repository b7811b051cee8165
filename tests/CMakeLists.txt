# Integration tests of the real binaries live here; unit tests sit beside their components.
