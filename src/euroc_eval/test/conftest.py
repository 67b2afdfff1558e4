"""The markers of euroc_eval's tests."""


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "ray_integration: runs harness jobs through a local Ray instance (needs ROS and ray); "
        "deselect with -m 'not ray_integration'",
    )
