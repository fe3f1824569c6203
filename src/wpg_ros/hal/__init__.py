"""The NAO hardware abstraction: the ``nao_hal`` node, its safety filter, backends and sensors."""
