#!/usr/bin/python3
# SPDX-License-Identifier: MIT
# tests/api/webhook_receiver.py: a webhook receiver on loopback for the API tests.
# Usage: webhook_receiver.py LOG PORTFILE [--port N] [--fail N] [--secret-file F]
# Listens on 127.0.0.1 (port N, or any free port), writes the port to PORTFILE, and appends
# one JSON line per POST to LOG: the path, the Velum-* headers, the body as received, and
# whether its Velum-Signature is the HMAC-SHA256 of the body under the secret. The first N
# requests are answered 500 (a receiver that fails), the rest 204.
import argparse
import hashlib
import hmac
import http.server
import json
import sys

ap = argparse.ArgumentParser()
ap.add_argument("log")
ap.add_argument("portfile")
ap.add_argument("--port", type=int, default=0)
ap.add_argument("--fail", type=int, default=0)
ap.add_argument("--secret-file")
args = ap.parse_args()
secret = open(args.secret_file, "rb").read().strip() if args.secret_file else b""
state = {"seen": 0}


class Hook(http.server.BaseHTTPRequestHandler):
    def do_POST(self):
        n = int(self.headers.get("Content-Length", "0"))
        body = self.rfile.read(n)
        sig = self.headers.get("Velum-Signature", "")
        want = "sha256=" + hmac.new(secret, body, hashlib.sha256).hexdigest()
        state["seen"] += 1
        code = 500 if state["seen"] <= args.fail else 204
        rec = {"path": self.path, "event": self.headers.get("Velum-Event"),
               "delivery": self.headers.get("Velum-Delivery"),
               "content_type": self.headers.get("Content-Type"),
               "signature_ok": hmac.compare_digest(sig, want),
               "answered": code, "body": body.decode("utf-8")}
        with open(args.log, "a") as f:
            f.write(json.dumps(rec) + "\n")
        self.send_response(code)
        self.send_header("Content-Length", "0")
        self.end_headers()

    def log_message(self, fmt, *a):
        pass


srv = http.server.HTTPServer(("127.0.0.1", args.port), Hook)
with open(args.portfile + ".tmp", "w") as f:
    f.write(str(srv.server_address[1]))
import os
os.rename(args.portfile + ".tmp", args.portfile)
sys.stdout.flush()
srv.serve_forever()
