"""The one exception family the command line turns into a one-line message."""


class GbumpError(ValueError):
    """Bad input: a configuration, scene, mesh, image or stream that cannot be used.

    The message is one line and names what is wrong and where (file, key,
    line). The command line prints it as it is, without a traceback.
    """


class ConfigError(GbumpError):
    """A configuration value or file that is out of range or malformed."""


class SceneError(GbumpError):
    """A scene file, mesh, image or built-in scene name that cannot be used."""


class ToolError(GbumpError):
    """An external tool (Yosys, Verilator, SymbiYosys) failed or could not run; the message names it."""


def limit_reached(text: str) -> str | None:
    """The resource limit that a tool's failure ``text`` shows it ran into, in the user's terms, or None."""
    if any(s in text for s in ("Cannot allocate memory", "mmap failed", "MemoryError", "out of memory",
                               "std::bad_alloc", "virtual memory exhausted")):
        return "it ran out of memory (is a memory limit set, ulimit -v?)"
    if "File too large" in text:
        return "the file-size limit was reached (ulimit -f)"
    return None


class AccuracyWarning(UserWarning):
    """The configuration cannot reach the accuracy a scene asks for (the run goes on)."""
