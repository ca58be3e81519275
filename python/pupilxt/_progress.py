"""Progress display for long pupilxt calls: a tqdm bar when tqdm is importable (terminal or
notebook), else one plain line on stderr rewritten in place."""
import sys


class _TqdmReporter:
    def __init__(self, tqdm):
        self._tqdm = tqdm
        self._bar = None
        self._what = None

    def __call__(self, what, done, total):
        if self._bar is None or what != self._what:
            if self._bar is not None:
                self._bar.close()
            self._bar = self._tqdm(total=total, desc=what or "pupilxt", leave=False)
            self._what = what
        self._bar.total = total
        self._bar.n = done
        self._bar.refresh()

    def close(self):
        if self._bar is not None:
            self._bar.close()


class _LineReporter:
    def __init__(self, stream):
        self._stream = stream
        self._shown = False

    def __call__(self, what, done, total):
        percent = 100.0 * done / total if total else 0.0
        self._stream.write("\rpupilxt: %s %d/%d (%.0f %%)   " % (what, done, total, percent))
        self._stream.flush()
        self._shown = True

    def close(self):
        if self._shown:
            self._stream.write("\n")
            self._stream.flush()


def is_bool(value):
    """True for a bool or a numpy bool: what a flag accepts (pupilxt's flags and progress=)."""
    return isinstance(value, bool) or type(value).__name__ == "bool_"


def progress_reporter(progress):
    """None for progress=False; a callable (what, done, total) with .close() otherwise. A
    callable given as `progress` is used as it is (it gets no close)."""
    if callable(progress):
        class _Callable:
            def __call__(self, what, done, total):
                progress(what, done, total)

            def close(self):
                pass
        return _Callable()
    # True or False (numpy's bools too); anything else is a TypeError, not a truth value.
    if not is_bool(progress):
        raise TypeError(f"progress: expected True, False or a callable, got {type(progress).__name__} {progress!r}")
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return _LineReporter(sys.stderr)
    return _TqdmReporter(tqdm)
