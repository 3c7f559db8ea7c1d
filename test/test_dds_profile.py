"""The package's Fast DDS discovery profile: where it is set, what it says, how to turn it off."""

import xml.etree.ElementTree as ET

from arc_force_control.ros.runtime import dds_profile, DDS_PROFILE_VARIABLE, ros_environment


def test_the_environment_carries_the_profile_unless_told_otherwise():
    env = ros_environment({})
    path = env[DDS_PROFILE_VARIABLE]
    assert path == dds_profile({}) and path.endswith('config/fastdds_profile.xml')
    assert ros_environment({DDS_PROFILE_VARIABLE: '/my/own.xml'})[DDS_PROFILE_VARIABLE] == \
        '/my/own.xml'
    assert DDS_PROFILE_VARIABLE not in ros_environment({'ARC_DDS_PROFILE': 'off'})


def test_the_profile_only_shortens_the_announcements():
    ns = {'d': 'http://www.eprosima.com'}
    root = ET.parse(dds_profile({})).getroot()
    participants = root.findall('d:profiles/d:participant', ns)
    assert len(participants) == 1 and participants[0].get('is_default_profile') == 'true'
    config = participants[0].find('d:rtps/d:builtin/d:discovery_config', ns)
    tags = [child.tag.split('}')[1] for child in config]
    assert tags == ['initialAnnouncements', 'leaseAnnouncement']
    initial = config.find('d:initialAnnouncements', ns)
    assert initial.find('d:count', ns).text == '20'
    assert initial.find('d:period/d:nanosec', ns).text == '100000000'
    lease = config.find('d:leaseAnnouncement', ns)
    assert (lease.find('d:sec', ns).text, lease.find('d:nanosec', ns).text) == ('0', '500000000')
