"""Sphinx directive ``pamident-cli``: a command's options, read from its argparse parser.

``docs/cli.md`` never lists an option by hand; it writes

    ```{pamident-cli} fit
    ```

and this extension builds :func:`pamident.cli.build_parser`, finds the sub-command and
renders its usage line, description and one entry per option (flags, metavar, choices,
required, help with the defaults the help states). Without an argument the directive
renders the global options and the list of commands. A command that exists in
:data:`pamident.cli.COMMANDS` but has no directive on any page is reported as a warning,
so ``make docs`` (warnings are errors) fails until the new command is documented.
"""

from __future__ import annotations

import argparse
from typing import ClassVar

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)


def _parser():
    from pamident.cli import build_parser

    return build_parser()


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _subcommand_help(parser: argparse.ArgumentParser) -> dict[str, str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return {a.dest: a.help or "" for a in action._choices_actions}
    return {}


def _find(path: list[str]) -> tuple[argparse.ArgumentParser, str]:
    parser = _parser()
    prog = "pamident"
    for name in path:
        subs = _subparsers(parser)
        if name not in subs:
            raise KeyError(f"pamident has no command {' '.join(path)!r}")
        parser = subs[name]
        prog = f"{prog} {name}"
    return parser, prog


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = argparse.HelpFormatter(parser.prog, width=88, max_help_position=40)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups,
                        prefix="")
    return formatter.format_help().strip()


def _invocation(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    formatter = parser._get_formatter()
    return formatter._format_action_invocation(action)


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help:
        return ""
    formatter = parser._get_formatter()
    return " ".join(formatter._expand_help(action).split())


def _paragraph(text: str) -> nodes.paragraph:
    return nodes.paragraph(text, text)


def _option_list(parser: argparse.ArgumentParser) -> nodes.definition_list:
    dl = nodes.definition_list(classes=["pamident-cli-options"])
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        item = nodes.definition_list_item()
        term = nodes.term()
        term += nodes.literal(text=_invocation(parser, action))
        item += term
        body = nodes.definition()
        text = _help(parser, action)
        extra = []
        if action.option_strings and action.required:
            extra.append("required")
        # choices are shown by the invocation itself unless a metavar hides them
        if action.choices is not None and action.metavar is not None \
                and not isinstance(action.choices, dict):
            extra.append("choices: " + ", ".join(map(str, action.choices)))
        if isinstance(action, argparse._AppendAction) and "repeatable" not in text:
            extra.append("repeatable")
        sentence = text
        if extra:
            sentence = f"{text} [{'; '.join(extra)}]" if text else f"[{'; '.join(extra)}]"
        body += _paragraph(sentence)
        item += body
        dl += item
    return dl


class PamidentCli(SphinxDirective):
    """``.. pamident-cli:: [COMMAND [SUBCOMMAND]]`` — usage, description and options."""

    optional_arguments = 2
    has_content = False
    option_spec: ClassVar[dict] = {"no-description": directives.flag}

    def run(self):
        path = list(self.arguments)
        try:
            parser, prog = _find(path)
        except KeyError as exc:
            logger.warning(str(exc), location=self.get_location())
            return []
        documented = self.env.domaindata.setdefault("pamident_cli", {})
        documented[" ".join(path)] = self.env.docname
        out = []
        usage = nodes.literal_block(_usage(parser), _usage(parser), language="text")
        out.append(usage)
        if parser.description and "no-description" not in self.options:
            out.append(_paragraph(" ".join(parser.description.split())))
        out.append(_option_list(parser))
        subs = _subparsers(parser)
        if subs:
            helps = _subcommand_help(parser)
            dl = nodes.definition_list(classes=["pamident-cli-commands"])
            for name in subs:
                item = nodes.definition_list_item()
                term = nodes.term()
                term += nodes.literal(text=f"{prog} {name}")
                item += term
                body = nodes.definition()
                body += _paragraph(helps.get(name, ""))
                item += body
                dl += item
            out.append(dl)
        return out


def _every_command() -> list[str]:
    """Every command and sub-command path, e.g. ``["fit", "synth", "synth passive"]``."""
    out = []

    def walk(parser, path):
        for name, sub in _subparsers(parser).items():
            out.append(" ".join([*path, name]))
            walk(sub, [*path, name])

    walk(_parser(), [])
    return out


def _check_all_documented(app, env):
    documented = env.domaindata.get("pamident_cli", {})
    for command in _every_command():
        if command not in documented:
            logger.warning(f"pamident {command}: command has no '{{pamident-cli}} {command}' "
                           "directive in docs/ (document every command in docs/cli.md)")


def _purge(app, env, docname):
    documented = env.domaindata.get("pamident_cli", {})
    for key in [k for k, v in documented.items() if v == docname]:
        del documented[key]


def _merge(app, env, docnames, other):
    env.domaindata.setdefault("pamident_cli", {}).update(
        other.domaindata.get("pamident_cli", {}))


def setup(app):
    app.add_directive("pamident-cli", PamidentCli)
    app.connect("env-check-consistency", _check_all_documented)
    app.connect("env-purge-doc", _purge)
    app.connect("env-merge-info", _merge)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
