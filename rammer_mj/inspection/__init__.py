"""Technical inspection: identify a gun's parameters from measured traces and judge its rammer.

One idea a file:

- ``units``, ``traces``: measured CSVs with their units, read into SI;
- ``sensors``: the measurement model (sample rate, noise, quantisation, lag, range);
- ``spec``: the inspection file and every check on it;
- ``stage1``: the paper's closed-form estimates (b_D off load, R1/R2 from flows, C01/C02);
- ``parameters``, ``problems``, ``residuals``, ``fit``: stage 2, the least-squares fit;
- ``parallel``: the one function every batch of trials goes through;
- ``identifiability``: what the measurements do not settle, and which sensor would;
- ``verdict``: predictions over elevation from the fitted covariance, acceptance;
- ``plots``, ``report``, ``display``: what people read;
- ``workflow``: the whole inspection (``rammer_mj.inspect``); ``cli``: ``rammer-mj inspect``.
"""

from .sensors import Sensor, Sensors, load_sensors, measure, measured_csv, write_measured
from .spec import Inspection, load_inspection
from .workflow import inspect

__all__ = ["Inspection", "Sensor", "Sensors", "inspect", "load_inspection", "load_sensors",
           "measure", "measured_csv", "write_measured"]
