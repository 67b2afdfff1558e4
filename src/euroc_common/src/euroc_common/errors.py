"""The exception family of euroc_common."""


class ConversionError(ValueError):
    """A message or array that cannot be converted; the message says which field."""

    def __init__(self, field, message):
        self.field = field
        super().__init__(f"{field}: {message}")
