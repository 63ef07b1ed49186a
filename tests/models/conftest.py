"""Set-up shared by the tests of the contact law (models.wheel_rail) on the diverging route."""
import pytest

from contact.route_tables import route_tables
from models.scenario import ContactParameters
from models.track import RigidTrack
from models.wheel_rail import WheelRailContact
from turnout_fe.layout import TurnoutLayout


@pytest.fixture(scope="module")
def diverging_law():
    """``(layout, tables, law)``: the diverging route's layout and contact tables, and the default contact law on
    a rigid track of its rails. Per module, as a law keeps the state of its last evaluation."""
    layout = TurnoutLayout()
    tables = route_tables("diverging")
    law = WheelRailContact(layout, tables, RigidTrack(("div_left", "main_right", "div_right", "nose_main", "nose_div",
                                                       "check_div")), ContactParameters())
    return layout, tables, law
