"""Writing a benchmark's result (imports nothing of the benchmarks, so any of them can use it)."""
import json


def print_and_save(result: dict, path: str | None) -> dict:
    """Print ``result`` as JSON and write it to ``path`` (when given); return it."""
    print(json.dumps(result, indent=1))
    save_json(result, path)
    return result


def save_json(result: dict, path: str | None) -> None:
    """Write ``result`` as JSON to ``path``; nothing when ``path`` is None."""
    if path:
        with open(path, "w") as fh:
            json.dump(result, fh, indent=2)
