"""The package's exceptions: one base class, one subclass per cause.

Every error the client or the environment raises is a
:class:`BindingAffordancesError`; catch a subclass to handle one cause. The
subclasses also derive from the matching built-in exception, so code that
catches ``ValueError`` or ``ConnectionError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "BindingAffordancesError",
    "ServerConnectionError",
    "CertificateError",
    "AuthenticationError",
    "InvalidArgumentError",
    "SessionNotFoundError",
    "ServerBusyError",
    "SimulationError",
]


class BindingAffordancesError(Exception):
    """Base class of every error raised by ``binding_affordances``."""


class ServerConnectionError(BindingAffordancesError, ConnectionError):
    """The simulation server cannot be reached (wrong address, not running, network down)."""


class CertificateError(ServerConnectionError):
    """TLS failed: the server's certificate was refused (not signed by ``ca_cert``, a CA
    certificate used as the server's own, not for the host name) or the handshake failed.
    Retrying does not help; the message says what to change."""


class AuthenticationError(BindingAffordancesError, PermissionError):
    """The server refused the token (missing or wrong ``token=``)."""


class InvalidArgumentError(BindingAffordancesError, ValueError):
    """An argument is invalid: an unknown object, an action outside the table, a bad option."""


class SessionNotFoundError(BindingAffordancesError, LookupError):
    """The server no longer has the session (closed, expired after idling, or restarted)."""


class ServerBusyError(BindingAffordancesError):
    """The server or the session is busy: it holds as many sessions as it may
    (its ``--max-sessions``), its frame budget is spent, or the session was
    still running another request after the client's retries."""


class SimulationError(BindingAffordancesError, RuntimeError):
    """The simulation cannot go on (its physics diverged) until the environment is reset."""
