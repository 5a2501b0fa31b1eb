"""The top of the string: the top drive and its speed controller (issue 15; docs/top-drive.md).

:mod:`.tuning` the torsional impedance zeta and the gains of each controller, :mod:`.filters`
the Tustin discretisation of the Z-Torque filters, :mod:`.controller` the PI law discretised
for the Newmark step, :mod:`.reflection` the reflection coefficient R(f) of the top.  The
compiled step is :mod:`drillstring.dynamics.kernels.topdrive`.
"""
