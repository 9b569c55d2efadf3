<scene version="3.0.0">
	<!-- a shapegroup (a mesh and a turned card) placed three times by instances -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="40"/>
		<transform name="to_world">
			<lookat origin="0, 2, 6" target="0, 0.5, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf>
	</shape>
	<shape type="shapegroup" id="group">
		<shape type="obj">
			<string name="filename" value="ball.obj"/>
			<transform name="to_world"><scale value="0.4"/><translate y="0.4"/></transform>
			<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.4, 0.2"/></bsdf>
		</shape>
		<shape type="rectangle">
			<transform name="to_world"><scale value="0.3"/><translate y="0.3" z="0.45"/></transform>
			<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.9"/></bsdf></bsdf>
		</shape>
	</shape>
	<shape type="instance"><ref id="group"/><transform name="to_world"><translate x="-1.3"/></transform></shape>
	<shape type="instance"><ref id="group"/><transform name="to_world"><rotate y="1" angle="40"/><scale value="1.5"/></transform></shape>
	<shape type="instance"><ref id="group"/><transform name="to_world"><translate x="1.3" z="0.5"/></transform></shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
