"""MkDocs hook: generate configuration.md from drillstring.config at build time, so that the
reference can never be out of date (drillstring.output.config_reference does the work)."""

from mkdocs.structure.files import File


def on_files(files, config):
    from drillstring.output.config_reference import markdown

    files.append(File.generated(config, "configuration.md", content=markdown()))
    return files
