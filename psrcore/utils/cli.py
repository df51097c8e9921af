"""A command line made from a function's keywords: the benchmarks' ``python bench_x.py ...``.

The workflow calls each benchmark's ``run(output, *, ...)`` as a function (rule ``bench_*``);
:func:`call_from_command_line` gives the same function to a shell, one flag per keyword
(``--n-objects`` for ``n_objects``), so the flags are never written twice.
"""

import argparse
import inspect
import json
import typing


def _flag_type(name, parameter, hints):
    """``add_argument`` keywords of one keyword-only parameter, from its hint or its default."""
    hint, default = hints.get(name), parameter.default
    hint_args = [a for a in typing.get_args(hint) if a is not type(None)]
    if hint is dict or dict in hint_args or isinstance(default, dict):
        return {"type": json.loads, "help": "JSON"}
    if isinstance(default, tuple | list) or typing.get_origin(hint) in (tuple, list):
        items = [a for a in hint_args if a is not Ellipsis]
        item = items[0] if items else type(default[0]) if default else str
        return {"type": item, "nargs": "*"}
    if isinstance(default, bool):
        return {"type": lambda text: text.lower() in ("1", "true", "yes")}
    return {"type": str if default is None else type(default)}


def command_line_parser(function, description=None):
    """The parser of ``function(output, *, ...)``: ``--output`` (required) and a flag per
    keyword-only parameter; a flag left out keeps the function's default."""
    parser = argparse.ArgumentParser(
        description=description or inspect.getdoc(function),
        argument_default=argparse.SUPPRESS,
    )
    parser.add_argument("--output", required=True, help="JSON file to write")
    hints = typing.get_type_hints(function)
    for name, parameter in inspect.signature(function).parameters.items():
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY:
            flag = "--" + name.replace("_", "-")
            parser.add_argument(flag, **_flag_type(name, parameter, hints))
    return parser


def call_from_command_line(function, argv=None, description=None):
    """Call ``function`` with the parsed command line ``argv`` (default: ``sys.argv[1:]``)."""
    options = vars(command_line_parser(function, description).parse_args(argv))
    return function(**options)
