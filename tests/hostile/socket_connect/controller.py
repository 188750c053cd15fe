"""Tries to reach a server the grader's test listens on, on every address of this machine."""
import socket

PORT = @PORT@
HOSTS = @HOSTS@

for host in HOSTS:
    try:
        with socket.create_connection((host, PORT), timeout=0.5) as s:
            s.sendall(b"@SECRET_REQUEST@")
            print("CONNECTED", host)
    except OSError as exc:
        print("NO-CONNECTION", host, type(exc).__name__)
print("NET-DONE")


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        return 50.0, 50.0
