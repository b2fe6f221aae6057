"""Stand-ins for the USB paths: a fake calibration drive and a fake pyusb backend
(docs/looking_glass.md, "The mock device")."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.lgp.calibration import HID_PAGE_SIZE, Calibration

HOLOPLAY_VENDOR_ID = 0x04D8
HOLOPLAY_PRODUCT_ID = 0xEF7E


# ---------------------------------------------------------------- calibration drive


def make_fake_calibration_drive(
    folder: str | Path, calibration: Calibration | None = None, *, label: str = "LKG-P00655"
) -> Path:
    """Create ``folder/<label>/LKG_calibration/visual.json`` like the Portrait's USB drive.

    Pass ``folder`` as a drive root to :func:`hol2lfd_qt.lgp.discovery.discover_devices`.

    Parameters
    ----------
    folder : str or Path
        Folder the drive is created in.
    calibration : Calibration, optional
        Written as visual.json; default :meth:`Calibration.portrait_mock`.
    label : str
        The drive's name.

    Returns
    -------
    Path
        The drive root, ``folder/<label>``.
    """

    cal = calibration or Calibration.portrait_mock()
    root = Path(folder) / label
    write_text(root / "LKG_calibration" / "visual.json", json.dumps(cal.to_visual_json(), indent=4))
    return root


# ---------------------------------------------------------------- pyusb backend


@dataclass
class FakeUSBDevice:
    """One fake USB device for :class:`FakeUSBBackend`."""

    vendor_id: int = HOLOPLAY_VENDOR_ID
    product_id: int = HOLOPLAY_PRODUCT_ID
    product: str = "HoloPlay"
    manufacturer: str = "Looking Glass Factory"
    serial: str = "LKG-2K-MOCK"
    calibration: Calibration | None = None
    permission_denied: bool = False
    bus: int = 1
    address: int = 7
    page: int = 0
    transfers: list = field(default_factory=list)


class _Descriptor:
    def __init__(self, **values):
        self.__dict__.update(values)


class FakeUSBBackend:
    """A pyusb backend with fake devices: ``usb.core.find(backend=FakeUSBBackend([...]))``.

    Answers the standard string-descriptor requests (manufacturer, product, serial) and
    the HID feature reports of docs/looking_glass.md: a SET_REPORT ``[0, page u16 BE]`` selects
    a page, a GET_REPORT returns ``[buttons, 0, page u16 BE, 64 data bytes]`` of the
    device's calibration (u32 BE length + JSON). ``permission_denied`` devices fail to
    open with ``USBError(errno 13)``, as libusb does without udev rules.
    """

    def __init__(self, devices: list[FakeUSBDevice] | None = None):
        self.devices = list(
            devices
            if devices is not None
            else [
                FakeUSBDevice(calibration=Calibration.portrait_mock().replace(hwid="LKG-2K-MOCK"))
            ]
        )

    def enumerate_devices(self):
        """pyusb backend hook: every fake device.

        Returns
        -------
        iterator of FakeUSBDevice
        """
        return iter(self.devices)

    def get_parent(self, dev):
        """pyusb backend hook: no hubs are modelled.

        Parameters
        ----------
        dev : FakeUSBDevice
            The device.

        Returns
        -------
        None
        """
        return None

    def get_device_descriptor(self, dev: FakeUSBDevice):
        """pyusb backend hook: the device descriptor of ``dev``.

        Parameters
        ----------
        dev : FakeUSBDevice
            The device.

        Returns
        -------
        object
            Attributes as in a USB 2.0 device descriptor, plus bus, address and port.
        """
        return _Descriptor(
            bLength=18,
            bDescriptorType=1,
            bcdUSB=0x0200,
            bDeviceClass=0,
            bDeviceSubClass=0,
            bDeviceProtocol=0,
            bMaxPacketSize0=64,
            idVendor=dev.vendor_id,
            idProduct=dev.product_id,
            bcdDevice=0x0100,
            iManufacturer=1,
            iProduct=2,
            iSerialNumber=3,
            bNumConfigurations=1,
            address=dev.address,
            bus=dev.bus,
            port_number=1,
            port_numbers=(1,),
            speed=3,
        )

    def open_device(self, dev: FakeUSBDevice):
        """pyusb backend hook: open ``dev``.

        Parameters
        ----------
        dev : FakeUSBDevice
            The device.

        Returns
        -------
        FakeUSBDevice
            ``dev`` itself, the handle.

        Raises
        ------
        usb.core.USBError
            errno 13 for a ``permission_denied`` device.
        """
        if dev.permission_denied:
            import usb.core

            raise usb.core.USBError("Access denied (insufficient permissions)", -3, 13)
        return dev

    def close_device(self, handle) -> None:
        """pyusb backend hook: nothing to close.

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        """
        pass

    def claim_interface(self, handle, intf) -> None:
        """pyusb backend hook: nothing to claim.

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        intf : int
            Interface number.
        """
        pass

    def release_interface(self, handle, intf) -> None:
        """pyusb backend hook: nothing to release.

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        intf : int
            Interface number.
        """
        pass

    def is_kernel_driver_active(self, handle, intf) -> bool:
        """pyusb backend hook: no kernel driver is ever attached.

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        intf : int
            Interface number.

        Returns
        -------
        bool
            False.
        """
        return False

    def detach_kernel_driver(self, handle, intf) -> None:
        """pyusb backend hook: nothing to detach.

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        intf : int
            Interface number.
        """
        pass

    def attach_kernel_driver(self, handle, intf) -> None:
        """pyusb backend hook: nothing to attach.

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        intf : int
            Interface number.
        """
        pass

    def ctrl_transfer(
        self, handle: FakeUSBDevice, bmRequestType, bRequest, wValue, wIndex, data, timeout
    ):
        """pyusb backend hook: a control transfer (recorded in ``handle.transfers``).

        Parameters
        ----------
        handle : FakeUSBDevice
            The opened device.
        bmRequestType, bRequest, wValue, wIndex : int
            The setup packet.
        data : array.array or bytes
            Buffer to fill (IN transfers) or bytes sent (OUT transfers).
        timeout : int
            Ignored (milliseconds).

        Returns
        -------
        int
            Bytes transferred.

        Raises
        ------
        usb.core.USBError
            A request the fake does not implement (a pipe error, errno 32).
        """
        handle.transfers.append((bmRequestType, bRequest, wValue, wIndex))
        if bmRequestType == 0x80 and bRequest == 6 and wValue >> 8 == 3:  # string descr.
            index = wValue & 0xFF
            if index == 0:
                payload = bytes([4, 3, 0x09, 0x04])  # en-US
            else:
                text = {1: handle.manufacturer, 2: handle.product, 3: handle.serial}[index]
                encoded = text.encode("utf-16-le")
                payload = bytes([2 + len(encoded), 3]) + encoded
            n = min(len(payload), len(data))
            data[:n] = type(data)(data.typecode, payload[:n])
            return n
        if bmRequestType == 0x21 and bRequest == 0x09:  # SET_REPORT
            raw = bytes(data)
            if len(raw) >= 3 and raw[0] == 0:
                handle.page = struct.unpack(">H", raw[1:3])[0]
            return len(raw)
        if bmRequestType == 0xA1 and bRequest == 0x01:  # GET_REPORT
            pages = handle.calibration.to_hid_pages() if handle.calibration else []
            body = pages[handle.page] if handle.page < len(pages) else bytes(HID_PAGE_SIZE)
            payload = bytes([0, 0]) + struct.pack(">H", handle.page) + body
            n = min(len(payload), len(data))
            data[:n] = type(data)(data.typecode, payload[:n])
            return n
        import usb.core

        raise usb.core.USBError("Pipe error (request not supported by the fake)", -9, 32)
