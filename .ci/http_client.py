#!/usr/bin/env python3
"""An independent (non-Rust) client of `flexasm serve`: SPARQLWrapper and rdflib.

Usage: http_client.py BASE_URL TOKEN

BASE_URL is a running server with the BDU imported (`flexasm serve --load fixtures/thesis/bdu.json
--update-token TOKEN`). Checks, each printed as `PASS: ...` or `FAIL: ...`:

* SELECT through SPARQLWrapper (JSON results) equals the same SELECT run by rdflib's own SPARQL
  engine on the assembly graph fetched through the Graph Store Protocol (Turtle);
* CONSTRUCT through SPARQLWrapper, as Turtle and as RDF/XML, is isomorphic to rdflib's CONSTRUCT
  on that graph;
* ASK, and SPARQL Update through SPARQLWrapper: refused without the token, applied with it;
* a graph built in rdflib is PUT through /store (Turtle, 201), read back as Turtle and RDF/XML
  (same triple count, isomorphic), replaced (204), deleted (204), then answered 404 as
  application/problem+json;
* GET /openapi.json is a valid OpenAPI document (openapi-spec-validator).

Exits 0 if every check passed, 1 otherwise.
"""

import json
import sys
import urllib.error
import urllib.parse
import urllib.request

import rdflib
from rdflib.compare import isomorphic
from SPARQLWrapper import JSON, RDFXML, TURTLE, POST, SPARQLWrapper

ASSEMBLY = "https://flexasm.org/kb/bdu"
FA = "https://flexasm.org/ontology/assembly_base#"
SELECT = f"""PREFIX fa: <{FA}>
PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
SELECT ?label ?mass WHERE {{ ?p a fa:Part ; rdfs:label ?label ; fa:mass ?mass }} ORDER BY ?label"""
CONSTRUCT = f"""PREFIX fa: <{FA}>
PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
CONSTRUCT {{ ?p a fa:Part ; rdfs:label ?label }} WHERE {{ ?p a fa:Part ; rdfs:label ?label }}"""

failed = 0


def check(ok, what, detail=""):
    global failed
    if ok:
        print(f"PASS: {what}")
    else:
        failed += 1
        print(f"FAIL: {what}" + (f"\n      {detail}" if detail else ""))


def http(method, url, body=None, headers=None):
    req = urllib.request.Request(url, data=body, method=method, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, r.headers.get("Content-Type", ""), r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers.get("Content-Type", ""), e.read()


def endpoint(base, path):
    s = SPARQLWrapper(base + path)
    s.setTimeout(60)
    return s


def main(argv):
    if len(argv) != 2:
        print("usage: http_client.py BASE_URL TOKEN", file=sys.stderr)
        return 2
    base, token = argv[0].rstrip("/"), argv[1]
    graph_url = f"{base}/store?graph={urllib.parse.quote(ASSEMBLY, safe='')}"

    # The assembly graph through the Graph Store Protocol, parsed by rdflib.
    status, ctype, body = http("GET", graph_url, headers={"Accept": "text/turtle"})
    local = rdflib.Graph()
    try:
        local.parse(data=body, format="turtle")
        check(status == 200 and ctype.startswith("text/turtle") and len(local) > 1000,
              f"GET /store?graph=<{ASSEMBLY}> as Turtle: {len(local)} triples parsed by rdflib")
    except Exception as e:  # noqa: BLE001 - any parse failure is a failed check
        check(False, "GET /store as Turtle parses in rdflib", repr(e))

    # SELECT: SPARQLWrapper against the server, rdflib's engine on the fetched graph.
    s = endpoint(base, "/sparql")
    s.setQuery(SELECT)
    s.setReturnFormat(JSON)
    try:
        remote = s.query().convert()["results"]["bindings"]
        remote_rows = [(b["label"]["value"], float(b["mass"]["value"])) for b in remote]
        mine = [(str(r.label), float(r.mass)) for r in local.query(SELECT)]
        check(remote_rows == mine and len(mine) > 0,
              f"SELECT via SPARQLWrapper: {len(remote_rows)} rows, equal to rdflib's own evaluation",
              f"server {remote_rows[:3]}... rdflib {mine[:3]}...")
    except Exception as e:  # noqa: BLE001
        check(False, "SELECT via SPARQLWrapper", repr(e))

    # CONSTRUCT, in Turtle and RDF/XML.
    expected = local.query(CONSTRUCT).graph
    for fmt, name in [(TURTLE, "Turtle"), (RDFXML, "RDF/XML")]:
        s = endpoint(base, "/sparql")
        s.setQuery(CONSTRUCT)
        s.setReturnFormat(fmt)
        try:
            result = s.query().convert()
            g = result if isinstance(result, rdflib.Graph) else rdflib.Graph().parse(
                data=result, format="turtle" if fmt == TURTLE else "xml")
            check(isomorphic(g, expected),
                  f"CONSTRUCT via SPARQLWrapper as {name}: {len(g)} triples, isomorphic to rdflib's",
                  f"server {len(g)} triples, rdflib {len(expected)}")
        except Exception as e:  # noqa: BLE001
            check(False, f"CONSTRUCT via SPARQLWrapper as {name}", repr(e))

    # ASK and Update through SPARQLWrapper.
    probe = "<http://example.org/interop/s> <http://example.org/interop/p> \"python\""
    ask = f"ASK {{ GRAPH <http://example.org/interop> {{ {probe} }} }}"

    def asked():
        a = endpoint(base, "/sparql")
        a.setQuery(ask)
        a.setReturnFormat(JSON)
        return a.query().convert()["boolean"]

    upd = endpoint(base, "/update")
    upd.setMethod(POST)
    upd.setQuery(f"INSERT DATA {{ GRAPH <http://example.org/interop> {{ {probe} }} }}")
    try:
        upd.query()
        check(False, "SPARQL Update without the token is refused")
    except Exception as e:  # noqa: BLE001 - SPARQLWrapper raises on 403
        check("403" in str(e) or "Forbidden" in str(e) or "Unauthorized" in str(e),
              "SPARQL Update without the token is refused (403)", repr(e))
    try:
        check(asked() is False, "ASK via SPARQLWrapper: nothing was written by the refused update")
        upd.addCustomHttpHeader("Authorization", f"Bearer {token}")
        upd.query()
        check(asked() is True, "SPARQL Update via SPARQLWrapper with the token, then ASK is true")
    except Exception as e:  # noqa: BLE001
        check(False, "SPARQL Update via SPARQLWrapper with the token", repr(e))

    # Push and pull a graph through /store.
    g = rdflib.Graph()
    ex = rdflib.Namespace("http://example.org/interop#")
    g.add((ex.cell, rdflib.RDF.type, ex.Robot))
    g.add((ex.cell, rdflib.RDFS.label, rdflib.Literal("two-arm cell", lang="en")))
    g.add((ex.cell, ex.arms, rdflib.Literal(2)))
    arm = rdflib.BNode()
    g.add((ex.cell, ex.hasArm, arm))
    g.add((arm, rdflib.RDFS.label, rdflib.Literal("left")))
    url = f"{base}/store?graph={urllib.parse.quote('http://example.org/interop/pushed', safe='')}"
    auth = {"Authorization": f"Bearer {token}", "Content-Type": "text/turtle"}
    turtle = g.serialize(format="turtle").encode()
    status, _, body = http("PUT", url, turtle, auth)
    check(status == 201, f"PUT /store (Turtle from rdflib): {status} Created", body.decode(errors="replace"))
    for accept, fmt in [("text/turtle", "turtle"), ("application/rdf+xml", "xml")]:
        status, ctype, body = http("GET", url, headers={"Accept": accept})
        try:
            back = rdflib.Graph().parse(data=body, format=fmt)
            check(status == 200 and ctype.startswith(accept) and len(back) == len(g) and isomorphic(back, g),
                  f"GET /store as {accept}: {len(back)} triples (pushed {len(g)}), isomorphic")
        except Exception as e:  # noqa: BLE001
            check(False, f"GET /store as {accept} parses in rdflib", repr(e))
    status, _, _ = http("PUT", url, turtle, auth)
    check(status == 204, f"PUT /store again: {status} No Content (replaced)")
    status, _, _ = http("DELETE", url, headers={"Authorization": f"Bearer {token}"})
    check(status == 204, f"DELETE /store: {status}")
    status, ctype, body = http("GET", url)
    problem = json.loads(body) if ctype.startswith("application/problem+json") else {}
    check(status == 404 and problem.get("status") == 404 and "detail" in problem,
          f"GET /store after DELETE: {status} {ctype}")

    # The OpenAPI document.
    status, _, body = http("GET", f"{base}/openapi.json")
    try:
        from openapi_spec_validator import validate
        spec = json.loads(body)
        validate(spec)
        check(status == 200, f"GET /openapi.json is valid OpenAPI {spec.get('openapi')} ({len(spec['paths'])} paths)")
    except Exception as e:  # noqa: BLE001
        check(False, "GET /openapi.json is valid OpenAPI", repr(e)[:2000])

    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
