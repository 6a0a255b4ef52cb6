"""Shared numpy core: flight data, the wind-profile Kalman filter, the mass/thrust particle filter.

Nothing in ``core`` imports viser or any GUI: the browser app reads the snapshots computed here.
"""
