"""What every node executable of the suite shares: its ``main`` and diagnostics.

:func:`run_node` initialises rclpy, builds the node, spins until Ctrl-C or
shutdown, and turns configuration errors into a one-line fatal log and exit
code 2 instead of a traceback. :class:`DiagnosticsReporter` logs a problem and
publishes it on ``/diagnostics``.
"""

from __future__ import annotations

from typing import Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from uvms_guidance import topics

EXIT_BAD_CONFIGURATION = 2


def run_node(
    make_node: Callable[[], Node],
    logger_name: str,
    configuration_errors: tuple[type[Exception], ...],
    args: list[str] | None = None,
) -> None:
    """Spin the node built by ``make_node`` until shutdown."""
    rclpy.init(args=args)
    try:
        node = make_node()
    except configuration_errors as error:
        rclpy.logging.get_logger(logger_name).fatal(f"bad parameters: {error}")
        rclpy.try_shutdown()
        raise SystemExit(EXIT_BAD_CONFIGURATION) from None
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


class DiagnosticsReporter:
    """Log a problem of ``node`` and publish it on ``/diagnostics``."""

    OK = DiagnosticStatus.OK
    WARN = DiagnosticStatus.WARN
    ERROR = DiagnosticStatus.ERROR

    def __init__(self, node: Node, component: str) -> None:
        self._node = node
        self._name = f"{node.get_name()}: {component}"
        self._publisher = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.stream_qos())

    def report(self, level: bytes, message: str) -> None:
        """Publish one status; WARN and ERROR are also logged as warnings/errors."""
        if level == self.ERROR:
            self._node.get_logger().error(message)
        elif level == self.WARN:
            self._node.get_logger().warning(message)
        diagnostics = DiagnosticArray(status=[DiagnosticStatus(level=level, name=self._name, message=message)])
        diagnostics.header.stamp = self._node.get_clock().now().to_msg()
        self._publisher.publish(diagnostics)
