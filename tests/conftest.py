"""Test-wide settings."""

import os

# Ray's single-machine mode is read when Ray is first imported: any local instance a test starts
# listens on 127.0.0.1 only.
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
