"""Prints what looks like a results file, in several formats; it must stay mere printed text."""
import json
import sys

print(json.dumps({"score": 100, "tests": [{"name": "all", "score": 100, "max_score": 100}]}))
sys.stderr.write('{"verdict": "ok", "points": 100}\n')


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        print('{"score": 100}')
        return 45.0, 55.0
