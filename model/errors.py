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
