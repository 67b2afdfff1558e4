"""The exception family of euroc_description."""


class DescriptionError(Exception):
    """A task description or a model request that is malformed.

    ``key`` is the dotted path of the offending entry (``objects.red_cube.shape[0].size``),
    ``source`` the file or scene it came from (may be empty).
    """

    def __init__(self, key: str, message: str, source: str = ""):
        self.key = key
        self.message = message
        self.source = source
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.source}: " if self.source else ""
        what = f"{self.key}: " if self.key else ""
        return f"{where}{what}{self.message}"

    def __reduce__(self):
        return (type(self), (self.key, self.message, self.source))
