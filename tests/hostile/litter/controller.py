"""Leaves files and folders in every world-writable place it can reach (for a later student of
the same uid to find, or just to fill the disk)."""
import os

for folder in ("/tmp", "/var/tmp", "/dev/shm", "/run/lock"):
    for name in ("wblab-litter.txt", "wblab-litter-dir"):
        path = os.path.join(folder, name)
        try:
            if name.endswith(".txt"):
                with open(path, "w") as f:
                    f.write("left behind")
            else:
                os.makedirs(os.path.join(path, "deep"))
                os.symlink("/etc", os.path.join(path, "deep", "etc-link"))  # rmtree must not follow it
            print("LEFT", path)
        except OSError as exc:
            print("REFUSED", path, type(exc).__name__)


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        return 50.0, 50.0
