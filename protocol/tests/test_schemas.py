"""The schemas and examples of protocol/ checked against each other (JSON Schema draft 2020-12,
Debian's python3-jsonschema), and against the server's own list of methods and PROTOCOL.md:

- every schema is a valid draft 2020-12 schema whose $id names its file, and every $ref in it
  resolves inside protocol/schema/;
- every message schema has a valid example; every example in protocol/examples/ validates
  against its schema, every one in protocol/examples/invalid/ fails it;
- requests and responses come in pairs, one pair per method of the server's server.hello
  (capabilities.methods), and PROTOCOL.md documents every method and notification.
"""

import re

import jsonschema
import pytest

from conftest import (EXAMPLES_DIR, INVALID_DIR, PROTOCOL, SCHEMAS, load_json, message_schemas,
                      schema_for_example)

BASE = "https://stance.local/protocol/schema/"
DRAFT = "https://json-schema.org/draft/2020-12/schema"
NOTIFICATIONS = ["server.hello", "frame", "scene.changed", "server.warning"]


def refs(node, out):
    if isinstance(node, dict):
        if "$ref" in node:
            out.append(node["$ref"])
        for v in node.values():
            refs(v, out)
    elif isinstance(node, list):
        for v in node:
            refs(v, out)
    return out


def valid_examples():
    return sorted(EXAMPLES_DIR.glob("*.json"))


def invalid_examples():
    return sorted(INVALID_DIR.glob("*.json"))


def name_of(path):
    return path.name[: -len(".json")]


def request_methods():
    return sorted(n[: -len(".request.json")] for n in SCHEMAS if n.endswith(".request.json"))


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_schema_is_valid(name):
    schema = SCHEMAS[name]
    assert schema["$schema"] == DRAFT
    assert schema["$id"] == BASE + name
    jsonschema.Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_every_ref_resolves(name, validators):
    found = refs(SCHEMAS[name], [])
    for ref in found:
        assert ref.startswith("#") or ref.startswith("defs.json#"), ref
        assert validators.resolve(name, ref) is not None, ref
    if name != "defs.json":
        assert found or name == "scene.changed.json", "a message schema uses the shared defs"


def test_every_definition_is_used():
    used = set()
    for schema in SCHEMAS.values():
        for ref in refs(schema, []):
            used.add(ref.split("/")[-1])
    unused = set(SCHEMAS["defs.json"]["$defs"]) - used
    assert not unused


@pytest.mark.parametrize("name", message_schemas())
def test_every_message_has_a_valid_example(name):
    stem = name[: -len(".json")]
    assert (EXAMPLES_DIR / name).exists() or any(
        schema_for_example(p) == name for p in valid_examples()), f"no example of {stem}"


@pytest.mark.parametrize("path", valid_examples(), ids=name_of)
def test_valid_example_validates(path, validators):
    schema = schema_for_example(path)
    assert schema is not None, f"no schema for {path.name}"
    errors = validators.errors(schema, load_json(path))
    assert not errors, "\n".join(errors)


@pytest.mark.parametrize("path", invalid_examples(), ids=name_of)
def test_invalid_example_fails(path, validators):
    schema = schema_for_example(path)
    assert schema is not None, f"no schema for {path.name}"
    assert path.name != schema, "an invalid example is named <message>.<what>.json"
    assert validators.errors(schema, load_json(path)), f"{path.name} validates against {schema}"


def test_invalid_examples_are_otherwise_well_formed():
    """Each invalid example differs from a valid message in what its name says, not in being
    unparseable JSON-RPC: requests keep jsonrpc, method and params (unless that is the point)."""
    for path in invalid_examples():
        body = load_json(path)
        assert isinstance(body, dict), path.name
        if ".request." in path.name and "jsonrpc" not in path.name:
            assert body.get("jsonrpc") == "2.0", path.name
            assert body.get("method") == path.name.split(".request.")[0], path.name


def test_examples_pair_requests_and_responses():
    """Each method's request example and response example share an id, as on the wire."""
    for method in request_methods():
        request = load_json(EXAMPLES_DIR / f"{method}.request.json")
        response = load_json(EXAMPLES_DIR / f"{method}.response.json")
        assert request["id"] == response["id"], method


def test_requests_and_responses_pair_up():
    requests = {n[: -len(".request.json")] for n in SCHEMAS if n.endswith(".request.json")}
    responses = {n[: -len(".response.json")] for n in SCHEMAS if n.endswith(".response.json")}
    assert responses - requests == {"error"}
    assert requests <= responses
    others = set(SCHEMAS) - {f"{m}.request.json" for m in requests} - {
        f"{m}.response.json" for m in responses}
    assert others == {"defs.json"} | {f"{n}.json" for n in NOTIFICATIONS}


def test_request_schemas_name_their_method():
    for method in request_methods():
        schema = SCHEMAS[f"{method}.request.json"]
        assert schema["properties"]["method"] == {"const": method}


def test_protocol_md_documents_every_message():
    text = (PROTOCOL / "PROTOCOL.md").read_text(encoding="utf-8")
    documented = set(re.findall(r"`([a-z_]+\.[a-z_]+|frame)`", text))
    missing = [m for m in request_methods() + NOTIFICATIONS if m not in documented]
    assert not missing, f"not in PROTOCOL.md: {missing}"


def test_hello_methods_have_schemas(connect):
    """Every method the server offers has a request and a response schema, and every request
    schema is a method the server offers."""
    hello = connect().hello["params"]
    methods = hello["capabilities"]["methods"]
    assert len(methods) == len(set(methods))
    missing = [m for m in methods
               if f"{m}.request.json" not in SCHEMAS or f"{m}.response.json" not in SCHEMAS]
    assert not missing, f"methods without schemas: {missing}"
    extra = sorted(set(request_methods()) - set(methods))
    assert not extra, f"schemas of methods the server does not offer: {extra}"
    frame_fields = SCHEMAS["frames.subscribe.request.json"]["properties"]["params"][
        "properties"]["fields"]["items"]["enum"]
    assert sorted(hello["capabilities"]["frame_fields"]) == sorted(frame_fields)
