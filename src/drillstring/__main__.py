from drillstring.cli import console

console()
