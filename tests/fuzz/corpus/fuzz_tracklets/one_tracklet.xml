<?xml version="1.0" encoding="UTF-8" standalone="yes" ?>
<!DOCTYPE boost_serialization>
<boost_serialization signature="serialization::archive" version="9">
<tracklets class_id="0" tracking_level="0" version="0">
	<count>1</count>
	<item_version>1</item_version>
	<item class_id="1" tracking_level="0" version="1">
		<objectType>Car</objectType>
		<h>2.1672349</h>
		<w>1.7057118</w>
		<l>4.3293562</l>
		<first_frame>0</first_frame>
		<poses class_id="2" tracking_level="0" version="0">
			<count>1</count>
			<item_version>2</item_version>
			<item class_id="3" tracking_level="0" version="2">
				<tx>25.212516037456261</tx>
				<ty>8.6033915444744817</ty>
				<tz>-1.7921571450416216</tz>
				<rx>0</rx>
				<ry>0</ry>
				<rz>-3.1842001424562025</rz>
				<state>2</state>
				<occlusion>0</occlusion>
				<occlusion_kf>1</occlusion_kf>
				<truncation>0</truncation>
				<amt_occlusion>0</amt_occlusion>
				<amt_occlusion_kf>1</amt_occlusion_kf>
				<amt_border_l>0</amt_border_l>
				<amt_border_r>1</amt_border_r>
				<amt_border_kf>-1</amt_border_kf>
			</item>
		</poses>
		<finished>1</finished>
	</item>
</tracklets>
</boost_serialization>
