"""A small Language Server Protocol client: what an editor does, over a child's stdio.

``Client`` starts ``btc lsp`` (or any command), frames JSON-RPC messages with
``Content-Length`` headers, answers the server's own requests (``client/registerCapability``,
``workspace/configuration``) with null, and keeps notifications for the test to wait on.  Every
wait has a time-out (a guard against a hang, not a timing assertion).  Used by
tests/test_lsp.py and bench/lsp_speed.py.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

#: a guard against a server that never answers, not a timing assertion
HANG = 120.0


class ServerError(Exception):
    """The server answered a request with an error."""

    def __init__(self, error: dict) -> None:
        super().__init__(error.get("message", ""))
        self.error = error


def uri(path: str | os.PathLike) -> str:
    return Path(path).resolve().as_uri()


class Client:
    def __init__(self, argv: list[str] | None = None, cwd: str | os.PathLike | None = None):
        argv = argv or [sys.executable, "-m", "btc", "lsp", "--stdio"]
        self.stderr_file = open(os.devnull, "wb")  # noqa: SIM115
        self.process = subprocess.Popen(
            argv,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            cwd=cwd,
        )
        self._id = 0
        self._incoming: queue.Queue = queue.Queue()
        self.responses: dict[int, dict] = {}
        self.notifications: list[dict] = []
        self.stderr = b""
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=self._read_stderr, daemon=True).start()

    # -- the wire ------------------------------------------------------------------------------

    def _read(self) -> None:
        stream = self.process.stdout
        assert stream is not None
        while True:
            length = None
            while True:
                line = stream.readline()
                if not line:
                    self._incoming.put(None)
                    return
                line = line.strip()
                if not line:
                    break
                name, _, value = line.partition(b":")
                if name.lower() == b"content-length":
                    length = int(value)
            if length is None:
                continue
            body = stream.read(length)
            self._incoming.put(json.loads(body))

    def _read_stderr(self) -> None:
        assert self.process.stderr is not None
        for chunk in iter(lambda: self.process.stderr.read(4096), b""):
            self.stderr += chunk

    def send(self, message: dict) -> None:
        message = {"jsonrpc": "2.0", **message}
        body = json.dumps(message).encode("utf-8")
        assert self.process.stdin is not None
        self.process.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
        self.process.stdin.flush()

    def _pump(self, deadline: float) -> bool:
        """Handle one incoming message; False when the time is up or the server is gone."""
        try:
            message = self._incoming.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            return False
        if message is None:
            raise EOFError(f"the server closed its output; stderr: {self.stderr[-2000:]!r}")
        if "method" in message and "id" in message:  # a request of the server's
            self.send({"id": message["id"], "result": None})
        elif "method" in message:
            self.notifications.append(message)
        else:
            self.responses[message["id"]] = message
        return True

    # -- requests and notifications ------------------------------------------------------------

    def request(self, method: str, params: Any = None, timeout: float = HANG) -> Any:
        self._id += 1
        ident = self._id
        self.send({"id": ident, "method": method, "params": params})
        deadline = time.monotonic() + timeout
        while ident not in self.responses:
            if not self._pump(deadline):
                raise TimeoutError(f"no answer to {method} in {timeout} s")
        response = self.responses.pop(ident)
        if "error" in response:
            raise ServerError(response["error"])
        return response.get("result")

    def notify(self, method: str, params: Any = None) -> None:
        self.send({"method": method, "params": params})

    def wait(self, method: str, match=lambda params: True, timeout: float = HANG) -> dict:
        """The params of the first notification ``method`` not yet taken that ``match``es."""
        deadline = time.monotonic() + timeout
        while True:
            for i, n in enumerate(self.notifications):
                if n["method"] == method and match(n.get("params")):
                    del self.notifications[i]
                    return n.get("params")
            if not self._pump(deadline):
                raise TimeoutError(f"no {method} in {timeout} s")

    # -- what an editor does -------------------------------------------------------------------

    def initialize(self, root: str | os.PathLike | None = None, options: Any = None, **caps):
        params = {
            "processId": os.getpid(),
            "rootUri": uri(root) if root else None,
            "workspaceFolders": [{"uri": uri(root), "name": "root"}] if root else None,
            "capabilities": {
                "textDocument": {
                    "completion": {"completionItem": {"snippetSupport": True}},
                    "publishDiagnostics": {"relatedInformation": True},
                    **caps.get("text_document", {}),
                },
                "general": caps.get("general", {}),
            },
            "initializationOptions": options,
        }
        result = self.request("initialize", params)
        self.notify("initialized", {})
        return result

    def open(self, path: str | os.PathLike, text: str | None = None, version: int = 1) -> str:
        if text is None:
            text = Path(path).read_text(encoding="utf-8")
        u = uri(path)
        self.notify(
            "textDocument/didOpen",
            {"textDocument": {"uri": u, "languageId": "bt", "version": version, "text": text}},
        )
        return u

    def change(self, u: str, version: int, text: str, range: dict | None = None) -> None:
        change: dict = {"text": text}
        if range is not None:
            change["range"] = range
        self.notify(
            "textDocument/didChange",
            {"textDocument": {"uri": u, "version": version}, "contentChanges": [change]},
        )

    def diagnostics(self, u: str, version: int | None = None, timeout: float = HANG) -> list:
        """The next diagnostics published for ``u`` (for ``version``, when given)."""

        def match(p):
            return p["uri"] == u and (version is None or p.get("version") == version)

        return self.wait("textDocument/publishDiagnostics", match, timeout)["diagnostics"]

    def at(self, u: str, line: int, character: int) -> dict:
        return {"textDocument": {"uri": u}, "position": {"line": line, "character": character}}

    def close(self, timeout: float = HANG) -> int:
        """shutdown, exit: the server's exit code."""
        try:
            self.request("shutdown", None, timeout)
            self.notify("exit")
        except (OSError, EOFError):
            pass
        try:
            return self.process.wait(timeout)
        finally:
            self.kill()

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        for stream in (self.process.stdin, self.process.stdout, self.process.stderr):
            try:
                stream.close()  # type: ignore[union-attr]
            except OSError:
                pass
        self.stderr_file.close()

    def peak_memory(self) -> int | None:
        """The peak resident memory of the server so far, in bytes (Linux; None elsewhere)."""
        try:
            status = Path(f"/proc/{self.process.pid}/status").read_text()
        except OSError:
            return None
        for line in status.splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
        return None
