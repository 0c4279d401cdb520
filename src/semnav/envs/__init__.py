"""Adapters that expose semnav's ObjectNav task through other frameworks' environment APIs."""
