"""The framework's conductor (see README.md): scene starter, scheduler, views."""
