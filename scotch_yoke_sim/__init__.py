"""scotch-yoke-sim: spring-balanced Scotch yoke drives simulated in MuJoCo.

Reproduces Arakelian, Le Baron, Mkrtchyan (2016), "Design of Scotch yoke
mechanisms with improved driving dynamics". SI units throughout.
"""

__version__ = "0.1.0"
