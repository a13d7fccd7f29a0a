"""Tests of the analytic references and steady-state detection."""
